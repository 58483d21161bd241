"""The decoder's output: one frame per cycle (DESIGN.md section 2)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from accmocap.signal import SIGNAL


@dataclass
class DecodeResult:
    t_s: np.ndarray  # (n,) seconds from the first sample to each cycle's falling edge
    values: np.ndarray  # (n, 15) full-scale units (DC-restored level minus reference), or g
    flags: np.ndarray  # (n,) int, bits of SIGNAL.flags
    report: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def to_csv(self, path: str | Path) -> None:
        write_frames_csv(path, self.t_s, self.values, self.flags)


def write_frames_csv(
    path: str | Path, t_s: np.ndarray, values: np.ndarray, flags: np.ndarray
) -> None:
    """frames.csv: header ``t,s1x,...,s5z,flags``; t and values to 1e-6, flags as an integer."""
    header = ",".join(SIGNAL.frame_columns)
    row = ",".join(["%.6f"] * (1 + values.shape[1])) + ",%d\n"
    with open(path, "w", newline="") as fh:
        fh.write(header + "\n")
        table = np.column_stack([t_s, values]) if len(t_s) else np.zeros((0, 16))
        for start in range(0, len(t_s), 65536):
            rows = table[start : start + 65536].tolist()
            fl = np.asarray(flags[start : start + 65536]).astype(int).tolist()
            fh.write("".join([row % (*r, f) for r, f in zip(rows, fl)]))


def read_frames_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a frames.csv back: (t_s, values (n, 15), flags)."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return np.zeros(0), np.zeros((0, SIGNAL.data_slots)), np.zeros(0, dtype=int)
    return data[:, 0], data[:, 1:-1], data[:, -1].astype(int)
