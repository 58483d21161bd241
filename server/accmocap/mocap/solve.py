"""The batch solver (DESIGN.md section 2, items 3-5): a recording's frames in g to every bone's
R_global_from_limb, with the same steps as web/src/mocap/solve.ts: per bone, its sensor's
columns, optionally low-pass filtered (zero-phase), into the limb frame by R_limb_from_sensor,
then the shortest rotation to gravity and the bone's twist; per frame, the least reliable of the
bones' sensors.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from accmocap.mocap.chain import chain_positions
from accmocap.mocap.ground import ground_lift_m
from accmocap.mocap.orientation import global_from_limb, limb_reading
from accmocap.mocap.reliability import reliability
from accmocap.mocap.smoothing import lowpass_zero_phase
from accmocap.signal import SIGNAL


@dataclass
class SolveBone:
    sensor: int  # 0..4, or -1: no sensor (the bone stays at rest)
    R_limb_from_sensor: NDArray[np.float64]  # (3, 3)


def solve_frames(
    values_g: ArrayLike,
    bones: Sequence[SolveBone],
    twist_rad: ArrayLike | None = None,
    cutoff_hz: float | None = None,
    frame_hz: float = SIGNAL.nominal_cycle_hz,  # Hz: pass the frames' measured rate
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R_global_from_limb (n, B, 3, 3), reliability (n,)) from frames (n, 15) in g.

    twist_rad: (n, B) twist per frame and bone (e.g. from accmocap.mocap.twist_at), or None."""
    v = np.asarray(values_g, dtype=np.float64)
    n, B = v.shape[0], len(bones)
    R = np.broadcast_to(np.eye(3), (n, B, 3, 3)).copy()
    rel = np.ones(n)
    twist = np.zeros((n, B)) if twist_rad is None else np.asarray(twist_rad, float)
    for b, bone in enumerate(bones):
        if bone.sensor < 0:
            R[:, b] = global_from_limb(np.tile([0.0, 0.0, -1.0], (n, 1)), twist[:, b])
            continue
        a = v[:, 3 * bone.sensor : 3 * bone.sensor + 3]
        rel = np.minimum(rel, reliability(a))
        if cutoff_hz is not None and n > 0:
            a = lowpass_zero_phase(a, cutoff_hz, frame_hz)
        R[:, b] = global_from_limb(limb_reading(bone.R_limb_from_sensor, a), twist[:, b])
    return R, rel


def solve_root_m(
    R_global_from_limb: ArrayLike,
    parents: Sequence[int],
    length_m: ArrayLike,
    offset_m: ArrayLike,
    root_m: ArrayLike,
    ground_contact: bool,
) -> NDArray[np.float64]:
    """The root's position per frame (n, 3), m: the rig's root or, with ground contact
    (accmocap.mocap.ground), raised or lowered so the lowest joint touches z = 0; what an export
    writes and the viewport shows (web/src/mocap/solve.ts: solveRootM). Twist turns bones about
    the vertical and never changes a height, so the untwisted R is enough."""
    R = np.asarray(R_global_from_limb, dtype=np.float64)
    root = np.asarray(root_m, dtype=np.float64).reshape(3)
    out = np.broadcast_to(root, (R.shape[0], 3)).copy()
    if ground_contact and R.shape[0] and len(parents):
        start, end = chain_positions(R, parents, length_m, offset_m, root)
        out[:, 2] += ground_lift_m(start, end)
    return out
