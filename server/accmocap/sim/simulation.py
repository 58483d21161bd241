"""A simulated recording: motion -> board -> sound card -> WAV, generated lazily in blocks.

``simulate(...)`` returns a ``Simulation``; iterate ``blocks()`` (encoded sample blocks, in
order) or call ``write(...)``; ``simulate_to_wav(...)`` does both and writes the truth.

Time base: file sample m is at board time m / sample_rate, except that every dropped
(repeated) run shifts later samples earlier (later) by its length; the sidecar's ``events``
list each one with its true and file sample index.

The sidecar JSON (``metadata()``; written beside truth.csv with suffix .json) holds:
``params`` (every parameter as used), ``cycle_hz`` and ``board`` (clock offset, drift terms,
start phase, volts, ``offset_err_g`` and ``range_err`` (5, 3), ``sensor_matrix``),
``segments`` (``kind`` still / moving / knock / right_arm_still, ``t0_s``, ``t1_s``; pose H/V
for calibration), ``motion_info`` (bones, ``R_limb_from_sensor`` where there are limbs),
``events`` (drop / repeat / silence: ``true_sample``, ``file_sample``, ``t_s``, ``t_file_s``,
``length_samples``), ``n_samples``, ``sample_rate_hz`` and ``truth`` (columns, rate, units).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import soundfile as sf

from accmocap.signal import SIGNAL
from accmocap.sim import randomness
from accmocap.sim.board import Board
from accmocap.sim.card import (
    AnalogHighPass,
    DigitalHighPass,
    FirDecimator,
    RunEvents,
    StreamingResampler,
    draw_run_events,
)
from accmocap.sim.motions import Motion, make_motion
from accmocap.sim.params import resolve

BLOCK_S = 2.0  # seconds of card samples per block: bounded memory for hour-long takes
TRUTH_COLUMNS = ["t"] + list(SIGNAL.frame_columns[1 : 1 + SIGNAL.data_slots])
SIDECAR_FORMAT = "accmocap-sim/1"
_SFC_SET_ADD_PEAK_CHUNK = 0x1050  # libsndfile: the PEAK chunk carries a timestamp; drop it
_PCM_SCALE = {"PCM_16": 32768, "PCM_24": 1 << 23}


class Simulation:
    def __init__(
        self,
        motion: str,
        profile: str = "ideal",
        duration_s: float = 10.0,
        seed: int = 0,
        overrides: dict[str, Any] | None = None,
        template: str | None = None,
    ):
        from accmocap.errors import UserError

        if not (duration_s > 0):
            raise UserError("--duration must be a positive number of seconds")
        self.motion_spec = motion
        self.profile = profile
        self.duration_s = float(duration_s)
        self.seed = int(seed)
        self.params = resolve(profile, overrides)
        p = self.params
        self.template = template  # a skeleton template the sensors sit on (sim/templates.py)
        if template:
            from accmocap.sim.templates import make_template_motion

            self.motion: Motion = make_template_motion(
                motion, template, self.duration_s, self.seed, p
            )
        else:
            self.motion = make_motion(motion, self.duration_s, self.seed, p)
        self.board = Board(p, self.motion, self.seed)
        self.sample_rate = int(p["sample_rate"])
        self.card_rate = int(p["src_from_hz"] or p["sample_rate"])
        self.oversample = int(p["oversample"])
        self.hi_rate = self.card_rate * self.oversample
        self.n_nominal = round(self.duration_s * self.sample_rate)
        rng = randomness.generator(self.seed, randomness.STREAM_EVENTS)
        self.run_events = draw_run_events(
            rng,
            self.n_nominal,
            self.sample_rate,
            p["drop_rate_per_min"],
            p["repeat_rate_per_min"],
            p["run_min_samples"],
            p["run_max_samples"],
        )
        self.n_samples = self.n_nominal + sum(
            (e["length_samples"] if e["kind"] == "repeat" else -e["length_samples"])
            for e in self.run_events
        )
        self.events = list(self.run_events)
        if p["silence_s"] > 0:
            s0 = round(p["silence_at_s"] * self.sample_rate)
            n = round(p["silence_s"] * self.sample_rate)
            self.events.append(
                {
                    "kind": "silence",
                    "true_sample": s0,
                    "t_s": p["silence_at_s"],
                    "t1_s": p["silence_at_s"] + p["silence_s"],
                    "length_samples": n,
                    "file_sample": self.true_to_file_sample(s0),
                    "t_file_s": self.true_to_file_sample(s0) / self.sample_rate,
                }
            )
            self.events.sort(key=lambda e: e["true_sample"])

    # --- time bases --------------------------------------------------------------------------

    def true_to_file_sample(self, true_sample: int) -> int:
        shift = 0
        for e in self.run_events:
            if e["true_sample"] >= true_sample:
                break
            shift += e["length_samples"] if e["kind"] == "repeat" else -e["length_samples"]
        return int(true_sample + shift)

    # --- the signal path ---------------------------------------------------------------------

    def _card_blocks(self) -> Iterator[np.ndarray]:
        """Card-rate blocks (after the codec), from card sample -preroll on, in order."""
        p = self.params
        os_ = self.oversample
        hp = (
            AnalogHighPass(p["hp_hz"], p["hp_order"], p["hp_q"], self.hi_rate)
            if p["hp_hz"] > 0
            else None
        )
        fir = None
        if p["aa_cutoff"] > 0 and os_ > 1:
            fir = FirDecimator(
                p["aa_cutoff"] * self.card_rate,
                p["aa_width"] * self.card_rate,
                p["aa_atten_db"],
                self.hi_rate,
                os_,
            )
        lead_hi = fir.delay if fir else 0  # render ahead: the FIR's delay is compensated
        hp2 = DigitalHighPass(p["hp2_hz"], self.card_rate) if p["hp2_hz"] > 0 else None
        sigma = 0.0 if p["noise_dbfs"] is None else 10.0 ** (p["noise_dbfs"] / 20.0)
        sil0, sil1 = p["silence_at_s"], p["silence_at_s"] + p["silence_s"]
        left_gain = 10.0 ** (p["imbalance_db"] / 20.0)
        block = max(round(BLOCK_S * self.card_rate) // self._card_multiple, 1) * self._card_multiple
        c = -self.preroll_card
        dt = 1.0 / self.hi_rate
        while True:
            i = np.arange(c * os_, (c + block) * os_)
            t = (i + lead_hi) * dt
            left_v, right_v = self.board.render(t, dt)
            x = np.column_stack(
                [self.board.to_line_fs(left_v) * left_gain, self.board.to_line_fs(right_v)]
            )
            if p["silence_s"] > 0:
                x[(t >= sil0) & (t < sil1)] = 0.0  # the cable is out: the input sees nothing
            if hp is not None:
                x = hp.process(x)
            x = fir.process(x) if fir is not None else x[::os_]
            if sigma > 0:
                x = x + sigma * randomness.indexed_normal(
                    self.seed, randomness.STREAM_CARD_NOISE, c, block, 2
                )
            np.clip(x, -1.0, 1.0, out=x)  # the ADC's full scale
            if hp2 is not None:
                x = hp2.process(x)
            yield x
            c += block

    @property
    def _card_multiple(self) -> int:
        if self.card_rate == self.sample_rate:
            return 1
        return StreamingResampler(self.card_rate, self.sample_rate, 1).down

    @property
    def preroll_card(self) -> int:
        m = self._card_multiple
        return -(-round(self.params["preroll_s"] * self.card_rate) // m) * m

    def _nominal_blocks(self) -> Iterator[np.ndarray]:
        """Output-rate blocks, true sample 0 .. n_nominal - 1, before the recorder's faults."""
        if self.card_rate != self.sample_rate:
            rs = StreamingResampler(self.card_rate, self.sample_rate)
            discard = self.preroll_card * rs.up // rs.down + rs.delay_out
        else:
            rs = None
            discard = self.preroll_card
        remaining = self.n_nominal
        for x in self._card_blocks():
            if rs is not None:
                x = rs.process(x)
            if discard:
                cut = min(discard, len(x))
                x = x[cut:]
                discard -= cut
            if len(x) == 0:
                continue
            x = x[:remaining]
            remaining -= len(x)
            yield x
            if remaining <= 0:
                return

    def float_blocks(self) -> Iterator[np.ndarray]:
        """The file's samples as floats in [-1, 1], exactly what reading the WAV gives back."""
        p = self.params
        runs = RunEvents(self.run_events, p["run_max_samples"])
        for x in self._nominal_blocks():
            x = np.clip(x, -1.0, 1.0)
            if p["invert_left"]:
                x[:, 0] = -x[:, 0]
            if p["invert_right"]:
                x[:, 1] = -x[:, 1]
            if p["swap"]:
                x = x[:, ::-1]
            x = runs.process(x)
            yield self._quantise(x)

    def _quantise(self, x: np.ndarray) -> np.ndarray:
        enc = self.params["encoding"]
        if enc == "FLOAT":
            return x.astype(np.float32).astype(np.float64)
        scale = _PCM_SCALE[enc]
        return np.clip(np.round(x * scale), -scale, scale - 1) / scale

    def blocks(self) -> Iterator[np.ndarray]:
        """Encoded blocks ready for soundfile (int16, int32 or float32)."""
        enc = self.params["encoding"]
        for x in self.float_blocks():
            if enc == "PCM_16":
                yield np.round(x * 32768).astype(np.int16)
            elif enc == "PCM_24":
                yield (np.round(x * (1 << 23)).astype(np.int32) << 8)
            else:
                yield x.astype(np.float32)

    def audio(self) -> np.ndarray:
        """The whole file in memory, (n, 2) floats: for tests and short takes only."""
        return np.concatenate(list(self.float_blocks()))

    # --- outputs -----------------------------------------------------------------------------

    def write_wav(
        self, out_wav: str | Path, progress: Callable[[int, int], None] | None = None
    ) -> None:
        done = 0
        with sf.SoundFile(
            str(out_wav),
            "w",
            samplerate=self.sample_rate,
            channels=2,
            subtype=self.params["encoding"],
            format="WAV",
        ) as f:
            try:  # the PEAK chunk of float WAVs holds a timestamp: same seed must give same bytes
                sf._snd.sf_command(f._file, _SFC_SET_ADD_PEAK_CHUNK, sf._ffi.NULL, 0)
            except AttributeError:
                pass
            for blk in self.blocks():
                f.write(blk)
                done += len(blk)
                if progress is not None:
                    progress(done, self.n_samples)

    def write(
        self,
        out_wav: str | Path,
        truth_csv: str | Path | None = None,
        progress: Callable[[int, int], None] | None = None,
        into: tuple[Path, Path | None, Path | None] | None = None,
    ) -> dict[str, Any]:
        """The WAV, and with truth_csv the truth and its sidecar JSON; returns the metadata.
        ``into``: the files to write the three to instead (temporary ones beside them, renamed
        by the caller), the metadata naming out_wav and truth_csv all the same."""
        wav, truth, sidecar = into or (
            Path(out_wav),
            Path(truth_csv) if truth_csv is not None else None,
            sidecar_path(truth_csv) if truth_csv is not None else None,
        )
        self.write_wav(wav, progress)
        meta = self.metadata(truth_csv)
        meta["wav"] = Path(out_wav).name
        if truth is not None and sidecar is not None:
            self.write_truth_csv(truth)
            sidecar.write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n")
        return meta

    def truth_times(self) -> np.ndarray:
        rate = self.params["truth_hz"]
        return np.arange(int(np.floor(self.duration_s * rate)) + 1) / rate

    def truth(self) -> tuple[np.ndarray, np.ndarray]:
        """(t_s, values (n, 15) g): the specific force each sensor feels, before its errors."""
        t = self.truth_times()
        return t, self.motion.specific_force_g(t).reshape(len(t), -1)

    def write_truth_csv(self, truth_csv: str | Path) -> None:
        t_all = self.truth_times()
        step = int(self.params["truth_hz"] * 10)
        with open(truth_csv, "w", newline="") as fh:
            fh.write(",".join(TRUTH_COLUMNS) + "\n")
            for k in range(0, len(t_all), step):
                t = t_all[k : k + step]
                v = self.motion.specific_force_g(t).reshape(len(t), -1)
                np.savetxt(fh, np.column_stack([t, v]), fmt="%.6f", delimiter=",")

    def metadata(self, truth_csv: str | Path | None = None) -> dict[str, Any]:
        return _jsonable(
            {
                "format": SIDECAR_FORMAT,
                "motion": _portable_motion(self.motion_spec),
                **({"template": self.template} if self.template else {}),
                "profile": self.profile,
                "seed": self.seed,
                "duration_s": self.duration_s,
                "sample_rate_hz": self.sample_rate,
                "card_rate_hz": self.card_rate,
                "oversample": self.oversample,
                "n_samples": self.n_samples,
                "n_samples_nominal": self.n_nominal,
                "cycle_hz": self.board.cycle_hz,
                "params": self.params,
                "board": self.board.describe(),
                "motion_info": self.motion.info,
                "segments": self.motion.segments,
                "events": self.events,
                "truth": {
                    "csv": Path(truth_csv).name if truth_csv else None,
                    "rate_hz": self.params["truth_hz"],
                    "columns": TRUTH_COLUMNS,
                    "units": "g",
                    "meaning": "specific force in each sensor's frame, before its offset and "
                    "range errors (DESIGN.md section 2 sign convention)",
                },
                "time_base": "file sample m is at true time m / sample_rate_hz until the first "
                "drop or repeat; each event shifts later samples by its length",
            }
        )


def _portable_motion(spec: str) -> str:
    """``bvh:/some/where/walk.bvh`` -> ``bvh:walk.bvh``: a sidecar must not depend on the machine."""
    return f"bvh:{Path(spec[4:]).name}" if spec.startswith("bvh:") else spec


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x)
    return x


def simulate(
    motion: str,
    profile: str = "ideal",
    duration_s: float = 10.0,
    seed: int = 0,
    overrides: dict[str, str | float | int] | None = None,
    template: str | None = None,
) -> Simulation:
    """A lazy simulated recording (nothing is generated until its blocks are read)."""
    return Simulation(motion, profile, duration_s, seed, overrides, template)


def sidecar_path(truth_csv: str | Path) -> Path:
    return Path(truth_csv).with_suffix(".json")


def simulate_to_wav(
    out_wav: str | Path,
    truth_csv: str | Path | None = None,
    motion: str = "static",
    profile: str = "ideal",
    duration_s: float = 10.0,
    seed: int = 0,
    overrides: dict[str, str | float | int] | None = None,
    progress: Callable[[int, int], None] | None = None,
    template: str | None = None,
) -> dict[str, Any]:
    """Write the WAV (in blocks) and, if truth_csv is given, truth.csv and its sidecar JSON.

    Returns the metadata (the sidecar's content).
    """
    return simulate(motion, profile, duration_s, seed, overrides, template).write(
        out_wav, truth_csv, progress
    )
