"""The sound card and recorder (DESIGN.md section 1, "the analog path is not clean").

Streaming stages, each carrying its state across blocks (no stage holds a recording):

- ``AnalogHighPass``: the AC coupling, 1st order (coupling capacitor) or 2nd order with Q,
  as the bilinear transform of the analog prototype at the oversampled rate (close to exact).
- ``FirDecimator``: the codec's steep linear-phase anti-aliasing FIR, then decimation. It rings
  at every slot transition, as real codecs do. Its delay is compensated by rendering the board
  ahead by half its length, so file time equals board time.
- ``DigitalHighPass``: the codec's first-order DC blocker at the card rate.
- ``StreamingResampler``: polyphase rational sample-rate conversion with compensated delay.
- ``RunEvents``: dropped and repeated runs of samples (recorder buffer under-runs).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np
from scipy import signal


class AnalogHighPass:
    def __init__(self, hp_hz: float, order: int, q: float, fs_hz: float):
        w = 2 * np.pi * hp_hz
        if order == 1:
            b, a = [1.0, 0.0], [1.0, w]
        else:
            b, a = [1.0, 0.0, 0.0], [1.0, w / q, w * w]
        bz, az = signal.bilinear(b, a, fs=fs_hz)
        self.sos = signal.tf2sos(bz, az)
        self.zi: np.ndarray | None = None

    def process(self, x: np.ndarray) -> np.ndarray:
        """x: (n, channels)."""
        if self.zi is None:
            # start settled on the first block's mean level: the card was on before the take
            self.zi = signal.sosfilt_zi(self.sos)[:, :, None] * x.mean(axis=0)[None, None, :]
        y, self.zi = signal.sosfilt(self.sos, x, axis=0, zi=self.zi)
        return y


class DigitalHighPass(AnalogHighPass):
    def __init__(self, hp_hz: float, fs_hz: float):
        self.sos = signal.butter(1, hp_hz, "highpass", fs=fs_hz, output="sos")
        self.zi = None


class FirDecimator:
    """Linear-phase low-pass at ``fs_in``, keep every ``factor``-th sample (global phase 0)."""

    def __init__(
        self, cutoff_hz: float, width_hz: float, atten_db: float, fs_in: float, factor: int
    ):
        numtaps, beta = signal.kaiserord(atten_db, width_hz / (0.5 * fs_in))
        numtaps |= 1  # odd: an integer delay
        self.h = signal.firwin(numtaps, cutoff_hz, window=("kaiser", beta), fs=fs_in)
        self.delay = (numtaps - 1) // 2  # input samples
        self.factor = factor
        self.tail: np.ndarray | None = None

    def process(self, x: np.ndarray) -> np.ndarray:
        """x: (n, ch) with n a multiple of factor, starting at a multiple of factor."""
        if self.tail is None:
            self.tail = np.repeat(x[:1], len(self.h) - 1, axis=0)
        buf = np.concatenate([self.tail, x])
        self.tail = buf[len(buf) - (len(self.h) - 1) :]
        y = signal.oaconvolve(buf, self.h[:, None], mode="valid", axes=0)
        return y[:: self.factor]


class StreamingResampler:
    """Rational resampling fs_in -> fs_out, in blocks, output aligned to input time."""

    def __init__(self, fs_in: int, fs_out: int, taps_per_phase: int = 24):
        frac = Fraction(fs_out, fs_in)
        self.up, self.down = frac.numerator, frac.denominator
        k = max(self.up, self.down)
        half = taps_per_phase * k  # make the delay a whole number of output samples
        half = -(-half // self.down) * self.down
        numtaps = 2 * half + 1
        cutoff = 0.45 * min(fs_in, fs_out) * 2 / (fs_in * self.up)  # of the up-rate Nyquist
        self.h = self.up * signal.firwin(numtaps, cutoff, window=("kaiser", 8.0))
        self.delay_out = half // self.down  # output samples
        self.hist = np.zeros((0, 0))
        self.hist_start = 0  # global input index of hist[0], a multiple of down
        self.n_in = 0  # inputs received
        self.next_out = 0  # next global output index to emit (before delay removal)

    def process(self, x: np.ndarray) -> np.ndarray:
        if self.hist.size == 0:
            self.hist = np.zeros((0, x.shape[1]))
        buf = np.concatenate([self.hist, x])
        self.n_in += len(x)
        # outputs m with floor(m * down / up) <= n_in - 1 have all their inputs
        stop = -(-(self.n_in * self.up) // self.down)
        y = signal.upfirdn(self.h, buf, self.up, self.down, axis=0)
        j0 = self.hist_start * self.up // self.down
        out = y[self.next_out - j0 : stop - j0]
        self.next_out = stop
        # keep the inputs the next outputs still reach back to
        k_min = (self.next_out * self.down - len(self.h) + 1) // self.up
        keep_from = max(k_min // self.down * self.down, self.hist_start)
        self.hist = buf[keep_from - self.hist_start :]
        self.hist_start = keep_from
        return out


class RunEvents:
    """Drops and repeats at fixed true-sample indices, applied to a stream of blocks."""

    def __init__(self, events: list[dict[str, Any]], max_run: int):
        self.events = sorted(events, key=lambda e: e["true_sample"])
        self.history = np.zeros((0, 2))
        self.max_run = max_run
        self.pos = 0  # true index of the next input sample

    def process(self, x: np.ndarray) -> np.ndarray:
        a, b = self.pos, self.pos + len(x)
        pieces = []
        cursor = a
        for ev in self.events:
            s, L = ev["true_sample"], ev["length_samples"]
            if ev["kind"] == "drop":
                lo, hi = max(s, a), min(s + L, b)
                if lo >= hi:
                    continue
                if lo > cursor:
                    pieces.append(x[cursor - a : lo - a])
                cursor = max(cursor, hi)
            elif ev["kind"] == "repeat" and a <= s < b:
                if s > cursor:
                    pieces.append(x[cursor - a : s - a])
                    cursor = s
                both = np.concatenate([self.history, x[: s - a]])
                pieces.append(both[len(both) - L :])
        if cursor < b:
            pieces.append(x[cursor - a :])
        both = np.concatenate([self.history, x])
        self.history = both[max(len(both) - self.max_run, 0) :]
        self.pos = b
        return np.concatenate(pieces) if pieces else x[:0]


def draw_run_events(
    rng: np.random.Generator,
    n_samples: int,
    fs_hz: float,
    drop_per_min: float,
    repeat_per_min: float,
    run_min: int,
    run_max: int,
) -> list[dict[str, Any]]:
    """Poisson-timed drops and repeats, kept apart from each other; file positions filled in."""
    minutes = n_samples / fs_hz / 60.0
    raw = []
    for kind, rate in (("drop", drop_per_min), ("repeat", repeat_per_min)):
        count = int(rng.poisson(rate * minutes)) if rate > 0 else 0
        for _ in range(count):
            raw.append(
                (
                    int(rng.integers(run_max + 1, max(n_samples - 2 * run_max, run_max + 2))),
                    kind,
                    int(rng.integers(run_min, run_max + 1)),
                )
            )
    raw.sort()
    events = []
    last_end = -1
    shift = 0  # file index - true index
    for s, kind, L in raw:
        if s <= last_end + 2 * run_max:
            continue
        ev = {
            "kind": kind,
            "true_sample": s,
            "t_s": s / fs_hz,
            "length_samples": L,
            "file_sample": s + shift,
            "t_file_s": (s + shift) / fs_hz,
        }
        shift += -L if kind == "drop" else L
        last_end = s + L
        events.append(ev)
    return events
