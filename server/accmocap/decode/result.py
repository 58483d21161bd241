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
    """frames.csv: header ``t,s1x,...,s5z,flags``; t to the microsecond, values to 1e-6."""
    header = ",".join(SIGNAL.frame_columns)
    with open(path, "w", newline="") as fh:
        fh.write(header + "\n")
        if len(t_s) == 0:
            return
        table = np.column_stack([t_s, values])
        fmt = ["%.6f"] + ["%.6f"] * values.shape[1]
        for start in range(0, len(t_s), 65536):
            stop = start + 65536
            rows = table[start:stop]
            fl = flags[start:stop]
            lines = [
                ",".join(f % v for f, v in zip(fmt, row)) + f",{int(f_)}"
                for row, f_ in zip(rows, fl)
            ]
            fh.write("\n".join(lines) + "\n")


def read_frames_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a frames.csv back: (t_s, values (n, 15), flags)."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return np.zeros(0), np.zeros((0, SIGNAL.data_slots)), np.zeros(0, dtype=int)
    return data[:, 0], data[:, 1:-1], data[:, -1].astype(int)
