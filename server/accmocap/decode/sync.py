"""Sync: edges of the counter's MSB, cycles from them, and which channel carries it.

DESIGN.md section 1: the right channel is a 50 % square wave whose falling edge starts slot 0 and
whose rising edge starts slot 8. AC coupling droops it between edges, so edges are found on a
short difference (a step of the whole swing within a few samples) rather than on a threshold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from accmocap.decode.tuning import tuning

try:  # built by `pip install -e .` where a C compiler exists (setup.py); optional
    from accmocap.decode import _kernels
except ImportError:  # pragma: no cover - exercised on machines without a compiler
    _kernels = None
from accmocap.signal import SIGNAL

# Half-width (samples) of the difference that sees an edge: the anti-aliasing filter spreads a
# step over 2-4 samples at any rate, since its cutoff follows the rate.
EDGE_SPAN = int(tuning("edges", "edge_span"))
# A step must be at least this fraction of the sync's full swing to count as an edge.
EDGE_FRACTION = tuning("edges", "edge_fraction")
# Sync swing below which the signal counts as absent (full-scale units, about -46 dBFS).
MIN_SWING_FS = tuning("edges", "min_swing_fs")
# Swing below which frames are flagged weak (about -30 dBFS).
WEAK_SWING_FS = tuning("edges", "weak_swing_fs")


@dataclass
class Edges:
    pos: np.ndarray  # (m,) sub-sample positions, samples from the buffer's start
    rising: np.ndarray  # (m,) bool
    step: np.ndarray  # (m,) signed step size, full-scale units


def sync_swing(sync: np.ndarray) -> float:
    """Robust peak-to-peak of a short difference: the size of one sync edge (full scale)."""
    if sync.size < 2 * EDGE_SPAN + 2:
        return 0.0
    d = sync[2 * EDGE_SPAN :] - sync[: -2 * EDGE_SPAN]
    hi = np.percentile(d, 99.7)
    lo = np.percentile(d, 0.3)
    return float(max(hi, -lo))


def find_edges(sync: np.ndarray, swing_fs: float, min_sep: int) -> Edges:
    """Edges of the sync square wave in ``sync`` (one channel), with sub-sample positions.

    ``swing_fs`` is the expected size of a step; ``min_sep`` the least distance in samples
    between two edges (a fraction of a half cycle).
    """
    s = EDGE_SPAN
    n = sync.size
    if n < 8 * s + 2 or swing_fs <= 0:
        return Edges(np.zeros(0), np.zeros(0, dtype=bool), np.zeros(0))
    thr = EDGE_FRACTION * swing_fs
    if _kernels is not None and sync.dtype == np.float32 and sync.flags.c_contiguous:
        return _find_edges_kernel(sync, s, thr, min_sep)
    # A step stays above threshold in the 2s-wide difference for several samples, so a scan of
    # every other sample finds every edge; the full-rate difference is then taken only there.
    hits = _coarse_hits(sync, s, 0.8 * thr)
    if hits.size == 0:
        return Edges(np.zeros(0), np.zeros(0, dtype=bool), np.zeros(0))
    near = _ranges_around(hits, 2)
    near = near[(near >= s) & (near < n - s)]
    d_near = np.abs(sync[near + s].astype(np.float64) - sync[near - s])
    above = d_near > thr
    idx = near[above]
    ad_idx = d_near[above]
    if idx.size == 0:
        return Edges(np.zeros(0), np.zeros(0, dtype=bool), np.zeros(0))
    # One peak per run of samples above threshold.
    breaks = np.flatnonzero(np.diff(idx) > 1) + 1
    starts = np.concatenate(([0], breaks))
    run_max = np.maximum.reduceat(ad_idx, starts)
    run_id = np.repeat(np.arange(starts.size), np.diff(np.append(starts, idx.size)))
    cand = np.flatnonzero(ad_idx == run_max[run_id])
    # the first maximum of each run
    _, first = np.unique(run_id[cand], return_index=True)
    peaks = idx[cand[first]]
    peak_ad = ad_idx[cand[first]]
    # Enforce a minimum separation (ringing or a glitch can split an edge).
    if peaks.size > 1:
        keep = np.ones(peaks.size, dtype=bool)
        gaps = np.diff(peaks)
        close = np.flatnonzero(gaps < min_sep)
        for i in close:  # rare: only on glitches
            if keep[i] and keep[i + 1]:
                if peak_ad[i + 1] > peak_ad[i]:
                    keep[i] = False
                else:
                    keep[i + 1] = False
        peaks = peaks[keep]
    # Drop edges too close to the buffer ends to measure.
    w = 3 * s + 2
    peaks = peaks[(peaks >= w) & (peaks < n - w - 1)]
    if peaks.size == 0:
        return Edges(np.zeros(0), np.zeros(0, dtype=bool), np.zeros(0))
    lo = sync[peaks - w].astype(np.float64)
    hi = sync[peaks + w].astype(np.float64)
    mid = 0.5 * (lo + hi)
    rising = hi > lo
    # Sub-sample 50 % crossing inside the window around the peak.
    off = np.arange(-2 * s, 2 * s + 1)
    win = sync[peaks[:, None] + off[None, :]].astype(np.float64) - mid[:, None]
    sgn = np.where(rising, 1.0, -1.0)[:, None]
    below = (win * sgn) < 0
    # last sample below mid followed by one at/above it
    cross = below[:, :-1] & ~below[:, 1:]
    has = cross.any(axis=1)
    j = np.argmax(cross, axis=1)
    a = np.take_along_axis(win, j[:, None], axis=1)[:, 0]
    b = np.take_along_axis(win, (j + 1)[:, None], axis=1)[:, 0]
    frac = np.where(b != a, -a / np.where(b != a, b - a, 1.0), 0.5)
    pos = peaks - 2 * s + j + frac
    pos = np.where(has, pos, peaks.astype(float))
    return Edges(pos.astype(float), rising, (hi - lo).astype(float))


def _find_edges_kernel(sync: np.ndarray, s: int, thr: float, min_sep: int) -> Edges:
    """find_edges in one C pass over a float32 sync, to the bit (the numpy path above is the
    reference; the passes over each block's sync were a third of the decode's main thread)."""
    cap = max(0, (sync.size - 2 * s + 1) // 2) + 1
    pos, step, peak_d = np.empty(cap), np.empty(cap), np.empty(cap)
    rising = np.empty(cap, dtype=np.uint8)
    peaks = np.empty(cap, dtype=np.int64)
    count = _kernels.find_edges(sync, s, thr, 0.8 * thr, min_sep, pos, rising, step, peaks, peak_d)
    return Edges(pos[:count].copy(), rising[:count].astype(bool), step[:count].copy())


def _coarse_hits(sync: np.ndarray, s: int, level: float) -> np.ndarray:
    """Every other sample's 2s-wide difference above ``level``: the sample between (the numpy
    path of find_edges; the C kernel does all of find_edges in one pass)."""
    n = sync.size
    coarse = np.abs(sync[2 * s :: 2] - sync[: n - 2 * s : 2])
    return np.flatnonzero(coarse > level) * 2 + s


def _ranges_around(hits: np.ndarray, r: int) -> np.ndarray:
    """The sorted union of [h - r, h + r] over the ascending hits (without a sort)."""
    breaks = np.flatnonzero(np.diff(hits) > 2 * r) + 1
    lo = hits[np.concatenate(([0], breaks))] - r
    hi = hits[np.concatenate((breaks - 1, [hits.size - 1]))] + r
    lengths = hi - lo + 1
    step = np.ones(int(lengths.sum()), dtype=np.int64)
    step[0] = lo[0]
    step[np.cumsum(lengths)[:-1]] = lo[1:] - hi[:-1]
    return np.cumsum(step)


@dataclass
class Cycles:
    fall: np.ndarray  # (c,) falling edge (slot 0 start), samples
    rise: np.ndarray  # (c,) rising edge (slot 8 start), samples
    next_fall: np.ndarray  # (c,) next falling edge (end of slot 15), samples
    swing: np.ndarray  # (c,) mean |step| of the three edges, full scale


PERIOD_HISTORY = int(
    tuning("edges", "period_history")
)  # earlier candidate cycles whose median period a new cycle is held to

PERIOD_TOLERANCE = tuning("edges", "period_tolerance")  # of the period (or one sample)


def assemble_cycles(
    edges: Edges, period_hint: float | None = None, history: np.ndarray | None = None
) -> tuple[Cycles, np.ndarray, np.ndarray]:
    """Falling-rising-falling triples that look like one whole cycle, no more, no less.

    Each candidate is held to the median period of the PERIOD_HISTORY candidates before it
    (``history`` carries those from earlier buffers; ``period_hint`` stands in while there are
    none): causal, so the live decoder can do the same. A cycle whose halves disagree with it (a
    dropped or repeated run of samples, a glitch) is left out, so no frame is ever made of
    shifted slots. Returns the cycles and every candidate's falling edge and period (the caller
    carries the history on).
    """
    pos, rising = edges.pos, edges.rising
    empty = Cycles(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0))
    if pos.size < 3:
        return empty, np.zeros(0), np.zeros(0)
    i = np.flatnonzero(~rising[:-2] & rising[1:-1] & ~rising[2:])
    if i.size == 0:
        return empty, np.zeros(0), np.zeros(0)
    f, r, f2 = pos[i], pos[i + 1], pos[i + 2]
    h1 = r - f
    h2 = f2 - r
    period = f2 - f
    hist = np.zeros(0) if history is None else np.asarray(history, float)[-PERIOD_HISTORY:]
    k = PERIOD_HISTORY
    padded = np.concatenate([np.full(k - hist.size, np.nan), hist, period])
    ref = np.full(period.size, np.nan)
    full = min(period.size, max(0, k - hist.size))  # rows from here on have a whole window
    windows = None
    if _kernels is not None:  # the same medians, without numpy's partition per row
        _kernels.window_medians(np.ascontiguousarray(padded, dtype=np.float64), k, full, ref)
    else:
        windows = np.lib.stride_tricks.sliding_window_view(padded, k)[: period.size]
        ref[full:] = np.median(windows[full:], axis=1)
    if full:
        if windows is None:
            windows = np.lib.stride_tricks.sliding_window_view(padded, k)[: period.size]
        head = windows[:full]
        have_head = np.isfinite(head).any(axis=1)
        if have_head.any():
            ref[:full][have_head] = np.nanmedian(head[have_head], axis=1)
    have = np.isfinite(ref)
    hint = period_hint if period_hint is not None else float(np.median(period))
    ref[~have] = hint
    tol = np.maximum(1.0, PERIOD_TOLERANCE * ref)
    ok = (
        (np.abs(period - ref) < tol)
        & (np.abs(h1 - 0.5 * ref) < tol)
        & (np.abs(h2 - 0.5 * ref) < tol)
    )
    sw = (np.abs(edges.step[i]) + np.abs(edges.step[i + 1]) + np.abs(edges.step[i + 2])) / 3.0
    return Cycles(f[ok], r[ok], f2[ok], sw[ok]), f, period


def slot_bounds(cycles: Cycles) -> np.ndarray:
    """(c, 17) sample positions of the slot boundaries: 0..7 between the falling and rising
    edge, 8..15 between the rising and the next falling edge (the 555 may run unevenly between
    edges, so each half is spaced by its own length)."""
    half = SIGNAL.slots_per_cycle // 2
    u = np.arange(half + 1) / half
    first = cycles.fall[:, None] + (cycles.rise - cycles.fall)[:, None] * u[None, :]
    second = cycles.rise[:, None] + (cycles.next_fall - cycles.rise)[:, None] * u[None, 1:]
    return np.concatenate([first, second], axis=1)


def half_wave_antisymmetry(x: np.ndarray, half_period: float) -> float:
    """How much x(t + T/2) = -x(t): -1 for the sync square wave (any coupling keeps it), far
    from -1 for the multiplexer staircase."""
    n = x.size
    k = int(np.floor(half_period))
    frac = half_period - k
    if n <= k + 2:
        return 0.0
    a = x[: n - k - 1]
    b = (1 - frac) * x[k : n - 1] + frac * x[k + 1 : n]
    a = a - a.mean()
    b = b - b.mean()
    den = np.sqrt(np.dot(a, a) * np.dot(b, b))
    return float(np.dot(a, b) / den) if den > 0 else 0.0


def fundamental_hz(x: np.ndarray, fs: float) -> float | None:
    """The cycle rate from the strongest spectral line within a factor of four of the nominal
    rate (wide, so that a file whose header has the wrong sample rate is still recognised and
    can be told so)."""
    nominal = SIGNAL.nominal_cycle_hz
    n = x.size
    if n < fs / nominal * 8:
        return None
    win = np.hanning(n)
    spec = np.abs(np.fft.rfft((x - x.mean()) * win))
    freqs = np.fft.rfftfreq(n, 1.0 / fs)
    band = (freqs > nominal / 4) & (freqs < nominal * 4)
    if not band.any():
        return None
    k = np.flatnonzero(band)[np.argmax(spec[band])]
    if 0 < k < spec.size - 1:
        a, b, c = np.log(spec[k - 1 : k + 2] + 1e-30)
        den = a - 2 * b + c
        delta = 0.5 * (a - c) / den if den != 0 else 0.0
    else:
        delta = 0.0
    return float((k + delta) * fs / n)
