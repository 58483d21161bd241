"""BVH out: the humanoid skeleton and its animation, streamed frame block by frame block.

- Y up, the actor facing +Z (accmocap.export.axes); units metres or centimetres.
- One ROOT (Hips) with 6 channels: `Xposition Yposition Zposition Zrotation Xrotation
  Yrotation`; every other joint 3: `Zrotation Xrotation Yrotation`. As in every BVH reader
  (Blender's, three.js's, MotionBuilder's), the rotation is R = Rz · Rx · Ry in the order
  listed, applied to the joint's OFFSET frame; angles in degrees.
- The ROOT's OFFSET is 0 0 0 and its position channels carry where it is: importers disagree on
  whether the root's position channels add to its OFFSET (three.js) or replace it (Blender), and
  with a zero OFFSET both read the same pose.
- OFFSETs are the rig's bone lengths in its rest pose (a T-pose); every leaf ends in an End
  Site along its bone, of the bone's length.
- Euler angles are unwrapped from frame to frame: of the two angle triples of each rotation
  (a, b, c) and (a + 180, 180 - b, c + 180), and of their turns by 360 degrees, each frame takes
  the one nearest the frame before, so importers interpolating between frames never spin.
- Numbers are written with "%.6f"-style formatting of Python (never the locale's), the frame
  time with 12 decimals (Blender derives its scene rate from it).
"""

from __future__ import annotations

from typing import IO

import numpy as np
from numpy.typing import NDArray

from accmocap.export.axes import M_YUP_FROM_GLOBAL, units_scale
from accmocap.export.pose import (
    CHUNK_FRAMES,
    ExportFrames,
    PoseSource,
    iter_poses,
    world_from_rest,
)
from accmocap.export.skeleton import Skeleton, humanoid_skeleton

EULER_ORDER = "ZXY"  # intrinsic: R = Rz Rx Ry, the channel order written
ANGLE_FMT = "%.4f"  # degrees
POSITION_FMT = "%.6f"


def _fmt(v: NDArray[np.float64] | list[float]) -> str:
    return " ".join(f"{x:.6f}" for x in v)


def hierarchy_text(skel: Skeleton, scale: float) -> str:
    """The HIERARCHY section (OFFSETs in file units, Y up)."""
    offsets = skel.rest_offsets_global() @ M_YUP_FROM_GLOBAL.T * scale
    ends = {i: M_YUP_FROM_GLOBAL @ v * scale for i, v in skel.end_sites_global().items()}
    children: dict[int, list[int]] = {i: [] for i in range(len(skel.names))}
    for i, p in enumerate(skel.parents):
        if p >= 0:
            children[p].append(i)
    rot = " ".join(f"{a}rotation" for a in EULER_ORDER)
    lines = ["HIERARCHY"]

    def joint(i: int, depth: int) -> None:
        pad = "\t" * depth
        if skel.parents[i] < 0:
            lines.append(f"{pad}ROOT {skel.names[i]}")
            lines.append(pad + "{")
            lines.append(f"{pad}\tOFFSET 0.000000 0.000000 0.000000")
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition {rot}")
        else:
            lines.append(f"{pad}JOINT {skel.names[i]}")
            lines.append(pad + "{")
            lines.append(f"{pad}\tOFFSET {_fmt(offsets[i])}")
            lines.append(f"{pad}\tCHANNELS 3 {rot}")
        for c in children[i]:
            joint(c, depth + 1)
        if i in ends:
            lines.append(f"{pad}\tEnd Site")
            lines.append(pad + "\t{")
            lines.append(f"{pad}\t\tOFFSET {_fmt(ends[i])}")
            lines.append(pad + "\t}")
        lines.append(pad + "}")

    joint(0, 0)
    return "\n".join(lines) + "\n"


def local_rotations_yup(skel: Skeleton, R: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, B, 3, 3) each joint's rotation relative to its parent, in the Y-up frame."""
    W = world_from_rest(skel, R)
    local = W.copy()
    for i, p in enumerate(skel.parents):
        if p >= 0:
            local[:, i] = np.swapaxes(W[:, p], -1, -2) @ W[:, i]
    return M_YUP_FROM_GLOBAL @ local @ M_YUP_FROM_GLOBAL.T


def _wrap180(x: NDArray[np.float64]) -> NDArray[np.float64]:
    return (x + 180.0) % 360.0 - 180.0


class EulerUnwrapper:
    """Continuous Euler angles over a stream of chunks (the state of the last frame is kept)."""

    def __init__(self, joints: int) -> None:
        self.prev: NDArray[np.float64] | None = None  # (J, 3) degrees, the last frame written
        self.joints = joints

    def __call__(self, local: NDArray[np.float64]) -> NDArray[np.float64]:
        e = euler_zxy_deg(local)
        alt = np.stack([e[..., 0] + 180.0, 180.0 - e[..., 1], e[..., 2] + 180.0], axis=-1)
        # d(canonical_i, chosen_{i-1}) against d(alternative_i, chosen_{i-1}): the two families
        # are mirror images, so "flip" only depends on the canonical triples of both frames
        prev_can = np.concatenate([e[:1] if self.prev is None else self.prev[None], e[:-1]])
        same = np.sum(_wrap180(e - prev_can) ** 2, axis=-1)
        cross = np.sum(_wrap180(alt - prev_can) ** 2, axis=-1)
        if self.prev is None:
            same[0], cross[0] = 0.0, 1.0
        flip = cross < same
        # frame 0 was compared with the previous chunk's chosen frame: its choice is absolute
        state = np.cumsum(flip, axis=0) % 2 == 1
        chosen = np.where(state[..., None], alt, e)
        # turns of 360 degrees: unwrap against the previous frame
        if self.prev is not None:
            chosen = np.concatenate([self.prev[None], chosen])
        out = np.unwrap(chosen, period=360.0, axis=0)
        if self.prev is not None:
            out = out[1:]
        self.prev = out[-1].copy()
        return out


def euler_zxy_deg(L: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 3) angles (Z, X, Y) in degrees of rotations (..., 3, 3) with R = Rz Rx Ry."""
    b = np.arcsin(np.clip(L[..., 2, 1], -1.0, 1.0))
    a = np.arctan2(-L[..., 0, 1], L[..., 1, 1])
    c = np.arctan2(-L[..., 2, 0], L[..., 2, 2])
    return np.degrees(np.stack([a, b, c], axis=-1))


def _driven_bones(skel: Skeleton, source: PoseSource) -> tuple[list[int], list[int]]:
    """The humanoid bones a rig bone moves, and for each its nearest moved ancestor (or -1).
    Every other joint's rotation relative to its parent is the identity: Euler (0, 0, 0)."""
    moved = [i for i, r in enumerate(skel.source) if r >= 0 and source.driven[r]]
    anc = []
    for i in moved:
        p = skel.parents[i]
        while p >= 0 and p not in moved:
            p = skel.parents[p]
        anc.append(p)
    return moved, anc


_YUP = [1, 2, 0]  # M_YUP_FROM_GLOBAL as a permutation: (M L M^T)[i, j] = L[_YUP[i], _YUP[j]]


def write_bvh(
    out: IO[str],
    source: PoseSource,
    frames: ExportFrames,
    units: str = "m",
    skel: Skeleton | None = None,
) -> int:
    """Writes the BVH to `out` chunk by chunk; returns the number of frames.

    Only the joints a sensor (or clip joint) moves are computed and formatted: the others'
    channels are constant (the root's place, and zero rotations), written as fixed text in the
    row template. For an hour at 60 fps this is 4x faster than the general path (iter_poses)
    and gives the same numbers (test_formats.py)."""
    scale = units_scale(units)
    skel = skel or humanoid_skeleton(source.rig)
    out.write(hierarchy_text(skel, scale))
    out.write("MOTION\n")
    out.write(f"Frames: {frames.count}\n")
    out.write(f"Frame Time: {1.0 / frames.fps:.12f}\n")
    J = len(skel.names)
    moved, anc = _driven_bones(skel, source)
    root = M_YUP_FROM_GLOBAL @ (skel.root_m + skel.offset_m[0]) * scale
    cells = [(POSITION_FMT % x).replace("%", "%%") for x in root]
    zero = ANGLE_FMT % 0.0
    angle_cells = [[zero] * 3 for _ in range(J)]
    for i in moved:
        angle_cells[i] = [ANGLE_FMT] * 3
    row = " ".join(cells + [c for j in range(J) for c in angle_cells[j]]) + "\n"
    unwrap = EulerUnwrapper(len(moved))
    R_rest_T = np.swapaxes(skel.R_rest, -1, -2)
    for first in range(0, frames.count, CHUNK_FRAMES):
        stop = min(first + CHUNK_FRAMES, frames.count)
        n = stop - first
        if not moved:
            out.write(row * n)
            continue
        R_rig = source.rig_pose(frames.times(first, stop))
        W = {i: R_rig[:, skel.source[i]] @ R_rest_T[i] for i in moved}
        local = np.stack(
            [W[i] if a < 0 else np.swapaxes(W[a], -1, -2) @ W[i] for i, a in zip(moved, anc)],
            axis=1,
        )
        local = local[..., _YUP, :][..., :, _YUP]
        euler = unwrap(local)  # (n, moved, 3) in channel order
        out.write((row * n) % tuple(euler.reshape(n, -1).ravel().tolist()))
    return frames.count


def write_bvh_general(
    out: IO[str],
    source: PoseSource,
    frames: ExportFrames,
    units: str = "m",
    skel: Skeleton | None = None,
) -> int:
    """The BVH through the general pose path (every joint computed): write_bvh's reference."""
    scale = units_scale(units)
    skel = skel or humanoid_skeleton(source.rig)
    out.write(hierarchy_text(skel, scale))
    out.write("MOTION\n")
    out.write(f"Frames: {frames.count}\n")
    out.write(f"Frame Time: {1.0 / frames.fps:.12f}\n")
    J = len(skel.names)
    row = " ".join([POSITION_FMT] * 3 + [ANGLE_FMT] * (3 * J)) + "\n"
    unwrap = EulerUnwrapper(J)
    for chunk in iter_poses(source, frames, skel=skel):
        n = chunk.times_s.size
        euler = unwrap(local_rotations_yup(skel, chunk.R))
        root = chunk.heads_m[:, 0] @ M_YUP_FROM_GLOBAL.T * scale
        data = np.concatenate([root, euler.reshape(n, 3 * J)], axis=1)
        out.write((row * n) % tuple(data.ravel().tolist()))
    return frames.count
