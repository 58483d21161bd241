"""Decoded frames kept beside a recording: lossless (float64) in an .npz blob.

frames.csv is stored too (written by DecodeResult.to_csv, so it is byte for byte the CLI's);
calibrated CSV and the binary form are made from the .npz on request.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def save_frames_npz(path: Path, t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> None:
    with open(path, "wb") as fh:
        np.savez(
            fh,
            t_s=np.asarray(t_s, dtype=np.float64),
            values=np.asarray(values, dtype=np.float64),
            flags=np.asarray(flags, dtype=np.int64),
        )


def load_frames_npz(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    with np.load(path) as data:
        return data["t_s"], data["values"], data["flags"]
