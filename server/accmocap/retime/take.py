"""A take to retime against: its paired sensors' |a| − 1 on the take's own clock.

A take is a recording (decoded here) or a frames.csv (`accmocap decode`'s output). Either way
the readings must be in g: a WAV needs ``--range``; a frames.csv is either decoded with
``--range`` already (its sensors read about 1 g) or gets it here. A sensor that reads nothing
like gravity is not in the take.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from accmocap.errors import UserError
from accmocap.mocap.peaks import sensor_curve_g
from accmocap.signal import SIGNAL

# median |a| of a sensor in g must lie in this range (a range-calibrated sensor reads ~1 g;
# full-scale levels read a fraction of it; an unplugged one reads about nothing)
G_RANGE = (0.7, 1.6)  # (a shin's median is ~1.3 g when walking at real speed)
ABSENT_G = 0.5  # a sensor whose median |a| stays below this is not in the take


@dataclass
class Take:
    path: Path
    t_s: np.ndarray  # (N,) frames.csv's clock, s
    a_g: np.ndarray  # (N, 5, 3) readings in g
    flags: np.ndarray  # (N,)

    def curves(self, sensors: list[int]) -> np.ndarray:
        """|a| − 1 (N, P) of the given sensors (1..5)."""
        return np.stack([sensor_curve_g(self.a_g[:, s - 1]) for s in sensors], axis=1)


def _median_g(values: np.ndarray) -> np.ndarray:
    a = values.reshape(len(values), SIGNAL.sensors, 3)
    return np.median(np.linalg.norm(a, axis=-1), axis=0)


def load_take(path: Path, range_file: Path | None, sensors: list[int]) -> Take:
    from accmocap.commands.ranges import load_ranges
    from accmocap.decode import decode_file, read_frames_csv

    for s in sensors:
        if not 1 <= s <= SIGNAL.sensors:
            raise UserError(
                f"sensor {s} is not on the board: its sensors are numbered 1 to {SIGNAL.sensors}"
            )
    ranges = load_ranges(range_file) if range_file else None
    if not path.exists():
        raise UserError(f"no such take: {path}")
    if path.suffix.lower() == ".csv":
        try:
            t_s, values, flags = read_frames_csv(path)
        except ValueError:
            raise UserError(f"{path.name} is not a frames.csv from `accmocap decode`") from None
        if values.shape[1:] != (SIGNAL.data_slots,):
            raise UserError(f"{path.name} is not a frames.csv from `accmocap decode`")
        already_g = ranges is None
    else:
        if ranges is None:
            raise UserError(
                f"{path.name} has no range calibration: add --range ranges.json (made once per "
                "board with `accmocap calibrate-range`), since peaks need readings in g"
            )
        result = decode_file(path)
        # as `accmocap decode --range` does: a sweep decoded with the other data polarity
        # would give every axis the wrong sign
        ranges.check_polarity(result.report["data_polarity"], str(range_file))
        t_s, values, flags = result.t_s, result.values, result.flags
        already_g = False
    if len(t_s) < 10:
        raise UserError(f"{path.name} holds only {len(t_s)} frames: too short to retime from")
    if ranges is not None:
        values = ranges.apply(values)
    med = _median_g(values)
    ok = (med > G_RANGE[0]) & (med < G_RANGE[1])
    if not ok.any():  # no sensor reads gravity: the values are not in g
        read = ", ".join(f"{m:.2f}" for m in med)
        if already_g:
            raise UserError(
                f"{path.name} is not range-calibrated (its sensors read {read} in median, not "
                "about 1 g): add --range ranges.json, or decode the take with --range"
            )
        raise UserError(
            f"with {range_file} the sensors of {path.name} read {read} g in median, not about "
            "1 g: is it this board's range calibration (and the frames.csv decoded without --range)?"
        )
    for s in sensors:
        if med[s - 1] < ABSENT_G:
            raise UserError(
                f"sensor {s} is not in {path.name}: it reads {med[s - 1]:.2f} g in median, not "
                "gravity's 1 g (unplugged?); pair a sensor the take has"
            )
        if not ok[s - 1]:
            raise UserError(
                f"sensor {s} of {path.name} reads {med[s - 1]:.2f} g in median, not about 1 g: "
                "its range calibration does not fit (calibrate it again with calibrate-range)"
            )
    return Take(path, t_s, values.reshape(-1, SIGNAL.sensors, 3), flags)
