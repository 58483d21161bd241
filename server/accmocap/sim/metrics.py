"""The yardsticks of every accuracy benchmark: decoded frames against the simulator's truth.

- ``truth_at_frames``: the truth where each slot was really sampled (slot k of a cycle starting
  at t is sampled at t + (k + 0.5) / 16 / cycle_hz);
- ``per_axis_linear_fit``: the best per-axis calibration truth ~ a v + b (what range
  calibration could at best achieve), so decoder errors are not confused with sensor errors;
- ``angle_error_deg``: per sensor, the angle between its estimated and true 3-vectors;
- ``still_frame_mask``: which frames lie wholly inside a still segment of the sidecar JSON;
- ``file_to_true_time``: undo the drops and repeats listed in the sidecar's events.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from accmocap.signal import SIGNAL

_SLOTS = SIGNAL.slots_per_cycle
_N = SIGNAL.data_slots
# value column (sensor * 3 + axis) -> its slot in the cycle
COLUMN_SLOT = np.empty(_N, dtype=int)
for _slot, (_s, _a) in enumerate(zip(SIGNAL.slot_sensor, SIGNAL.slot_axis)):
    COLUMN_SLOT[3 * _s + _a] = _slot


def truth_at_frames(
    truth_t: np.ndarray,
    truth_vals: np.ndarray,
    frame_t: np.ndarray,
    cycle_hz: float | np.ndarray,
) -> np.ndarray:
    """(n_frames, 15): each column interpolated at its own slot's mid time in each frame.

    cycle_hz: one rate, or one per frame (e.g. 1 / the frame spacing).
    """
    frame_t = np.asarray(frame_t, dtype=float)
    cycle = np.broadcast_to(np.asarray(cycle_hz, dtype=float), frame_t.shape)
    out = np.empty((len(frame_t), _N))
    for col in range(_N):
        t = frame_t + (COLUMN_SLOT[col] + 0.5) / _SLOTS / cycle
        out[:, col] = np.interp(t, truth_t, truth_vals[:, col])
    return out


def per_axis_linear_fit(values: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Least squares truth ~ a * v + b, per column; returns a * v + b (NaN rows ignored)."""
    values = np.asarray(values, dtype=float)
    truth = np.asarray(truth, dtype=float)
    fitted = np.full_like(values, np.nan)
    for col in range(values.shape[1]):
        v, y = values[:, col], truth[:, col]
        ok = np.isfinite(v) & np.isfinite(y)
        if ok.sum() < 2:
            continue
        A = np.column_stack([v[ok], np.ones(ok.sum())])
        (a, b), *_ = np.linalg.lstsq(A, y[ok], rcond=None)
        fitted[:, col] = a * v + b
    return fitted


def angle_error_deg(est: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(n, 5): angle in degrees between each sensor's estimated and true 3-vector."""
    e = np.asarray(est, dtype=float).reshape(len(est), -1, 3)
    t = np.asarray(truth, dtype=float).reshape(len(truth), -1, 3)
    # atan2(|e x t|, e . t): accurate at small angles, unlike arccos of the normalised dot
    cross = np.linalg.norm(np.cross(e, t), axis=-1)
    dot = np.sum(e * t, axis=-1)
    return np.degrees(np.arctan2(cross, dot))


def still_frame_mask(
    frame_t: np.ndarray,
    segments: list[dict[str, Any]],
    cycle_hz: float | np.ndarray,
    margin_s: float = 0.05,
    kinds: tuple[str, ...] = ("still",),
) -> np.ndarray:
    """True for frames whose whole cycle lies inside a still segment, margin_s from its ends.

    The margin lets the sensor's own low-pass settle after a move.
    """
    frame_t = np.asarray(frame_t, dtype=float)
    end = frame_t + 1.0 / np.broadcast_to(np.asarray(cycle_hz, dtype=float), frame_t.shape)
    mask = np.zeros(frame_t.shape, dtype=bool)
    for seg in segments:
        if seg.get("kind") not in kinds:
            continue
        mask |= (frame_t >= seg["t0_s"] + margin_s) & (end <= seg["t1_s"] - margin_s)
    return mask


def file_to_true_time(
    t_file_s: np.ndarray, events: list[dict[str, Any]], sample_rate_hz: float
) -> np.ndarray:
    """Map file times to true (board) times across the sidecar's drops and repeats.

    Samples inside a repeated run map to the time of their first appearance.
    """
    t = np.asarray(t_file_s, dtype=float)
    pos = t * sample_rate_hz  # file sample position
    true = pos.copy()
    for e in sorted(events, key=lambda e: e["file_sample"]):
        if e["kind"] == "drop":
            true = np.where(pos >= e["file_sample"], true + e["length_samples"], true)
        elif e["kind"] == "repeat":
            L = e["length_samples"]
            inside = (pos >= e["file_sample"]) & (pos < e["file_sample"] + L)
            true = np.where(inside, true - L, np.where(pos >= e["file_sample"] + L, true - L, true))
    return true / sample_rate_hz
