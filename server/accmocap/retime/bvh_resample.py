"""Writing a retimed BVH: the input's own hierarchy, its channels resampled at new times.

A stand-in until the BVH exporter of accmocap/export lands (issue 13); kept small and alone
so it can be swapped. Rotations are interpolated as rotations (slerp between the two
neighbouring keys, back to the joint's own Euler order, unwrapped so no angle jumps by 360°),
positions linearly. Times outside the clip hold its first or last frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from accmocap.errors import UserError
from accmocap.sim.bvh import Bvh


def resample_channels(bvh: Bvh, source_t: np.ndarray) -> np.ndarray:
    """Channel values (n, C) of the clip at source times (s)."""
    keys = np.arange(len(bvh.frames)) * bvh.frame_time_s
    t = np.clip(np.asarray(source_t, dtype=float), 0.0, keys[-1])
    out = np.empty((len(t), bvh.frames.shape[1]))
    for joint in bvh.joints:
        rot = [i for i, c in enumerate(joint.channels) if c.lower().endswith("rotation")]
        pos = [i for i, c in enumerate(joint.channels) if c.lower().endswith("position")]
        for i in pos:
            col = joint.channel_start + i
            out[:, col] = np.interp(t, keys, bvh.frames[:, col])
        if rot:
            cols = [joint.channel_start + i for i in rot]
            axes = "".join(joint.channels[i][0].upper() for i in rot)  # intrinsic, listed order
            if len(rot) != 3:  # not a full Euler triple: interpolate the angles themselves
                for col in cols:
                    out[:, col] = np.interp(t, keys, np.unwrap(bvh.frames[:, col], period=360))
                continue
            slerp = Slerp(keys, Rotation.from_euler(axes, bvh.frames[:, cols], degrees=True))
            angles = slerp(t).as_euler(axes, degrees=True)
            out[:, cols] = np.unwrap(angles, period=360.0, axis=0)
    return out


def write_retimed_bvh(
    src_path: Path, bvh: Bvh, source_t: np.ndarray, fps: float, out: Path
) -> None:
    """The input's HIERARCHY verbatim, then MOTION at fps with the channels at source_t."""
    text = src_path.read_text(errors="replace")
    head = text.partition("MOTION")[0].rstrip() + "\n"
    values = resample_channels(bvh, source_t)
    lines = [head, "MOTION\n", f"Frames: {len(values)}\n", f"Frame Time: {1.0 / fps:.7f}\n"]
    lines += [" ".join(f"{v:.5f}" for v in row) + "\n" for row in values]
    try:
        out.write_text("".join(lines))
    except OSError as exc:
        raise UserError(f"cannot write {out}: {exc.strerror}") from None
