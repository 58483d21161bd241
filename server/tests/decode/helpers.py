"""Shared by the decoder tests: simulate, decode, and measure against the truth."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from accmocap.decode import DecodeResult
from accmocap.sim import simulate_to_wav
from accmocap.sim.metrics import (
    angle_error_deg,
    file_to_true_time,
    per_axis_linear_fit,
    still_frame_mask,
    truth_at_frames,
)

REPO = Path(__file__).resolve().parents[3]
FIXTURES = REPO / "fixtures"


def simulate(tmp: Path, name: str, **kw) -> tuple[Path, Path, dict]:
    wav = tmp / f"{name}.wav"
    truth = tmp / f"{name}.csv"
    meta = simulate_to_wav(wav, truth, **kw)
    return wav, truth, meta


def fixture(name: str) -> tuple[Path, Path, dict]:
    folder = FIXTURES / name
    return (
        folder / "recording.wav",
        folder / "truth.csv",
        json.loads((folder / "truth.json").read_text()),
    )


def still_errors_deg(
    result: DecodeResult, truth_csv: Path, meta: dict, with_flags: bool = False
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Per-frame, per-sensor angle errors on still frames after the best per-axis linear fit
    (and those frames' flags, if asked)."""
    tv = np.loadtxt(truth_csv, delimiter=",", skiprows=1)
    t_true = file_to_true_time(result.t_s, meta.get("events", []), meta["sample_rate_hz"])
    truth = truth_at_frames(tv[:, 0], tv[:, 1:], t_true, meta["cycle_hz"])
    still = still_frame_mask(t_true, meta["segments"], meta["cycle_hz"])
    fitted = per_axis_linear_fit(result.values[still], truth[still])
    err = angle_error_deg(fitted, truth[still])
    return (err, result.flags[still]) if with_flags else err
