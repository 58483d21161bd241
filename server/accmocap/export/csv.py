"""CSV out, for analysis: `t` (seconds from the first frame written), then per humanoid bone its
head position in metres and its world rotation as a unit quaternion, in DESIGN.md's global frame
(z up, the actor facing +x at rest): `<bone>.px,<bone>.py,<bone>.pz,<bone>.qw,<bone>.qx,
<bone>.qy,<bone>.qz`. The rotation is R_global_from_limb (the limb frame of DESIGN.md: x along
the bone); w >= 0 on the first frame, then kept in one hemisphere from frame to frame.
Streamed block by block; `units` scales the positions (metres by default).
"""

from __future__ import annotations

from typing import IO

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from accmocap.export.axes import units_scale
from accmocap.export.gltf import hemisphere_continuous
from accmocap.export.pose import ExportFrames, PoseSource, iter_poses
from accmocap.export.skeleton import Skeleton, humanoid_skeleton


def csv_header(skel: Skeleton) -> str:
    cols = ["t"]
    for name in skel.names:
        cols += [f"{name}.{c}" for c in ("px", "py", "pz", "qw", "qx", "qy", "qz")]
    return ",".join(cols) + "\n"


def write_csv(
    out: IO[str],
    source: PoseSource,
    frames: ExportFrames,
    units: str = "m",
    skel: Skeleton | None = None,
) -> int:
    scale = units_scale(units)
    skel = skel or humanoid_skeleton(source.rig)
    B = len(skel.names)
    out.write(csv_header(skel))
    row = ",".join(["%.6f"] + ["%.6f"] * (7 * B)) + "\n"
    prev: NDArray[np.float64] | None = None
    for chunk in iter_poses(source, frames, skel=skel):
        n = chunk.times_s.size
        xyzw = Rotation.from_matrix(chunk.R.reshape(-1, 3, 3)).as_quat().reshape(n, B, 4)
        q = np.concatenate([xyzw[..., 3:], xyzw[..., :3]], axis=-1)  # w, x, y, z
        if prev is None:
            q = q * np.where(q[:1, :, :1] < 0, -1.0, 1.0)
            q = hemisphere_continuous(q)
        else:
            q = hemisphere_continuous(np.concatenate([prev[None], q]))[1:]
        prev = q[-1]
        t = (chunk.times_s - frames.start_s)[:, None]
        data = np.concatenate(
            [t, np.concatenate([chunk.heads_m * scale, q], axis=-1).reshape(n, 7 * B)], axis=1
        )
        out.write((row * n) % tuple(data.ravel().tolist()))
    return frames.count
