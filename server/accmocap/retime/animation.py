"""An animation to retime: a BVH clip and the points where its paired sensors sit.

Forward kinematics is the simulator's (accmocap.sim.bvh: BVH is Y-up, ours z-up; a clip is
scaled so its rest pose stands 1.7 m tall, since specific force needs metres). A pair
``JOINT=SENSOR`` puts the sensor on the bone that starts at JOINT, ``position`` of the way
towards its child (0.5: mid-bone, where the simulator mounts its sensors).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from accmocap.errors import UserError
from accmocap.sim import bvh as bvh_io

MIN_DURATION_S = 1.0  # s: shorter clips have too few peaks to retime from (issue 14 item 6)


@dataclass
class SensorPair:
    joint: str  # the BVH joint the bone starts at
    sensor: int  # 1..5, as printed on the board
    position: float = 0.5  # along the bone, 0 at the joint, 1 at its child


@dataclass
class Animation:
    path: Path
    bvh: bvh_io.Bvh
    duration_s: float  # source time of the last frame (the first is at 0)
    key_t_s: np.ndarray  # (F,) source time of each frame
    points_m: np.ndarray  # (F, P, 3) each pair's sensor point, metres, global z up
    spline: CubicSpline  # source time -> points (P, 3)
    # (F, P, 3, 3) each paired bone's orientation, global (z up) <- bone (the joint's frame)
    bone_rot: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3, 3)))

    def points_at(self, source_t: np.ndarray) -> np.ndarray:
        """Sensor points (n, P, 3) at source times, holding the first and last frame outside."""
        return self.spline(np.clip(source_t, 0.0, self.duration_s))

    def bone_rot_at(self, source_t: np.ndarray) -> np.ndarray:
        """The paired bones' orientations (n, P, 3, 3) at source times, interpolated linearly
        between keys element by element (keys are close: the small departure from a rotation
        does not change the direction of a vector much, and only directions are used)."""
        s = np.clip(np.asarray(source_t, dtype=np.float64), 0.0, self.duration_s)
        x = s / self.bvh.frame_time_s
        i = np.clip(np.floor(x).astype(int), 0, len(self.key_t_s) - 2)
        u = (x - i)[:, None, None, None]
        return (1.0 - u) * self.bone_rot[i] + u * self.bone_rot[i + 1]


def find_joint(bvh: bvh_io.Bvh, name: str, path: Path) -> int:
    names = [j.name for j in bvh.joints]
    if name in names:
        return names.index(name)
    lower = [n.lower() for n in names]
    if name.lower() in lower:
        return lower.index(name.lower())
    raise UserError(f"no joint {name!r} in {path.name}; its joints are: {', '.join(names)}")


def _bone(bvh: bvh_io.Bvh, j: int, name: str, path: Path) -> np.ndarray:
    try:
        return bvh_io._bone_vector(bvh, j)  # the simulator's choice: towards the farthest child
    except UserError:
        raise UserError(
            f"joint {name!r} of {path.name} has no bone after it (no child or zero length): "
            "pair the joint where the sensor's bone starts"
        ) from None


def _chains(bvh: bvh_io.Bvh, joints: list[int]) -> tuple[bvh_io.Bvh, dict[int, int]]:
    """The skeleton cut down to the paired joints and their ancestors (forward kinematics of a
    31-joint clip for two legs: a fifth of the work), and old index -> new index."""
    keep: set[int] = set()
    for j in joints:
        while j >= 0 and j not in keep:
            keep.add(j)
            j = bvh.joints[j].parent
    order = sorted(keep)  # parents come before their children in a BVH
    index = {old: new for new, old in enumerate(order)}
    cut = [
        replace(bvh.joints[j], parent=index.get(bvh.joints[j].parent, -1), children=[])
        for j in order
    ]
    return bvh_io.Bvh(cut, bvh.frames, bvh.frame_time_s), index


def load_animation(path: Path, pairs: list[SensorPair]) -> Animation:
    bvh = bvh_io.parse_bvh(path)
    frames = len(bvh.frames)
    duration_s = (frames - 1) * bvh.frame_time_s
    if duration_s < MIN_DURATION_S:
        raise UserError(
            f"{path.name} lasts only {duration_s:.2f} s ({frames} frames): retiming needs an "
            f"animation of at least {MIN_DURATION_S:g} s"
        )
    joints = [find_joint(bvh, p.joint, path) for p in pairs]
    height = bvh_io.standing_height(bvh)
    if height <= 0:
        raise UserError(f"{path.name}: the rest pose has no height, so its scale is unknown")
    scale = bvh_io.STANDING_HEIGHT_M / height
    chain, index = _chains(bvh, joints)
    R, p = bvh_io.forward_kinematics(chain)
    C = bvh_io.R_GLOBAL_FROM_BVH
    points = np.empty((frames, len(pairs), 3))
    rots = np.empty((frames, len(pairs), 3, 3))
    for k, (pair, j) in enumerate(zip(pairs, joints, strict=True)):
        bone = _bone(bvh, j, pair.joint, path)
        local = pair.position * bone
        jj = index[j]
        points[:, k] = scale * (p[:, jj] + np.einsum("fij,j->fi", R[:, jj], local)) @ C.T
        rots[:, k] = C @ R[:, jj]
    key_t = np.arange(frames) * bvh.frame_time_s
    spline = CubicSpline(key_t, points, axis=0)
    return Animation(path, bvh, duration_s, key_t, points, spline, rots)
