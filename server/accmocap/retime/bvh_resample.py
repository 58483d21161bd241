"""Writing a retimed BVH: the input's own hierarchy, its channels resampled at new times.

A stand-in until the BVH exporter of accmocap/export lands (issue 13); kept small and alone
so it can be swapped. Each channel is interpolated linearly between the two neighbouring keys,
as a 3D package interpolates a linear Euler curve; rotation channels are unwrapped first so no
angle jumps by 360° between keys. (Slerping whole rotations took 3 s of the 5 s that a
2-minute take needed, and at 30 keys per second the two differ by far less than a degree.)
Times outside the clip hold its first or last frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from accmocap.sim.bvh import Bvh


def unwrap_degrees(x: np.ndarray) -> np.ndarray:
    """numpy.unwrap(x, period=360, axis=0), computing the correction only where a step is 180°
    or more (rare in a clip; numpy's full pass took 0.5 s of a 10-minute take's retiming)."""
    dd = np.diff(x, axis=0)
    jump = np.abs(dd) >= 180.0
    out = np.array(x, dtype=float, copy=True)
    if not jump.any():
        return out
    d = dd[jump]
    dmod = np.mod(d + 180.0, 360.0) - 180.0
    dmod[(dmod == -180.0) & (d > 0)] = 180.0
    corr = np.zeros_like(dd)
    corr[jump] = dmod - d
    out[1:] += np.cumsum(corr, axis=0)
    return out


def resample_channels(bvh: Bvh, source_t: np.ndarray) -> np.ndarray:
    """Channel values (n, C) of the clip at source times (s)."""
    keys = np.arange(len(bvh.frames)) * bvh.frame_time_s
    t = np.clip(np.asarray(source_t, dtype=float), 0.0, keys[-1])
    out = np.empty((len(t), bvh.frames.shape[1]))
    rotation = np.zeros(bvh.frames.shape[1], dtype=bool)
    for joint in bvh.joints:
        for i, c in enumerate(joint.channels):
            rotation[joint.channel_start + i] = c.lower().endswith("rotation")
    values = bvh.frames.copy()
    values[:, rotation] = unwrap_degrees(values[:, rotation])
    # all channels at once: the key interval and fraction of every output time
    i = np.clip(np.searchsorted(keys, t, side="right") - 1, 0, len(keys) - 2)
    f = ((t - keys[i]) / (keys[i + 1] - keys[i]))[:, None]
    out = values[i] * (1.0 - f) + values[i + 1] * f
    return out


def write_retimed_bvh(
    src_path: Path, bvh: Bvh, source_t: np.ndarray, fps: float, out: Path
) -> None:
    """The input's HIERARCHY verbatim, then MOTION at fps with the channels at source_t."""
    text = src_path.read_text(errors="replace")
    head = text.partition("MOTION")[0].rstrip() + "\n"
    values = resample_channels(bvh, source_t)
    row = " ".join(["%.5f"] * values.shape[1]) + "\n"
    lines = [head, "MOTION\n", f"Frames: {len(values)}\n", f"Frame Time: {1.0 / fps:.7f}\n"]
    lines += [row % tuple(r) for r in values.tolist()]
    out.write_text("".join(lines))  # the command writes it through accmocap.commands.outputs
