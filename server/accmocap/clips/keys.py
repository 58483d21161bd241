"""An imported clip's keys: a keyframed animation resampled to a uniform rate, in our global frame
(DESIGN.md section 2: z up, the actor facing +x), as every joint's rotation from its rest pose.

- `quat_xyzw` (n, J, 4): W_j(t), the joint's world rotation relative to its rest pose (x, y, z,
  w), so the joint's bone points along W_j(t) · rest_dir_m[j] at frame t.
- `rest_dir_m` (J, 3): the joint's bone at rest, from its head to its child's (the first child,
  or its End Site), metres; `rest_head_m` (J, 3) its head at rest; `root_m` (n, 3) the root's
  head per frame.
- A session bone mapped to joint j (the clip's `bone_map`) plays R_global_from_limb(t) =
  W_j(t) · rest_limb_frame(rest_dir_m[j]) (accmocap.export.skeleton), so a BVH we exported
  plays back exactly the poses it was made from.

Stored as one .npz blob per clip beside the session (`clip_key`).
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from accmocap.errors import UserError


@dataclass
class ClipKeys:
    joints: list[str]
    parents: list[int]  # parents[i] < i, or -1
    fps: float  # frames per second
    rest_head_m: NDArray[np.float64]  # (J, 3)
    rest_dir_m: NDArray[np.float64]  # (J, 3)
    quat_xyzw: NDArray[np.float32]  # (n, J, 4)
    root_m: NDArray[np.float32]  # (n, 3)

    @property
    def frames(self) -> int:
        return int(self.quat_xyzw.shape[0])

    @property
    def duration_s(self) -> float:
        return (self.frames - 1) / self.fps

    def to_bytes(self) -> bytes:
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            joints=np.array(self.joints),
            parents=np.array(self.parents),
            fps=self.fps,
            rest_head_m=self.rest_head_m,
            rest_dir_m=self.rest_dir_m,
            quat_xyzw=self.quat_xyzw,
            root_m=self.root_m,
        )
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> ClipKeys:
        with np.load(io.BytesIO(data)) as d:
            return cls(
                [str(j) for j in d["joints"]],
                [int(p) for p in d["parents"]],
                float(d["fps"]),
                d["rest_head_m"],
                d["rest_dir_m"],
                d["quat_xyzw"],
                d["root_m"],
            )

    def rotations(self, frame_idx: NDArray[np.int64] | None = None) -> NDArray[np.float64]:
        """(n, J, 3, 3) W_j at the given frames (default: all)."""
        q = self.quat_xyzw if frame_idx is None else self.quat_xyzw[frame_idx]
        n, J = q.shape[:2]
        return (
            Rotation.from_quat(q.reshape(-1, 4).astype(np.float64)).as_matrix().reshape(n, J, 3, 3)
        )


def clip_key(session_id: str, clip_id: str) -> str:
    return f"clips/{session_id}/{clip_id}.npz"


_UP_CHAIN = ("spine", "back", "chest", "neck", "head", "abdomen")


def rest_directions(
    parents: list[int],
    heads: NDArray[np.float64],
    ends: dict[int, NDArray[np.float64]],
    names: list[str] | None = None,
) -> NDArray[np.float64]:
    """(J, 3) each joint's bone at rest: to its child with a length (of several, the one up the
    spine, else the first), else to its End Site; a joint with neither continues its parent."""
    J = len(parents)
    names = names or [""] * J
    out = np.zeros((J, 3))
    kids: dict[int, list[int]] = {j: [] for j in range(J)}
    for j, p in enumerate(parents):
        if p >= 0:
            kids[p].append(j)
    for j in range(J):
        order = sorted(kids[j], key=lambda c: not any(k in names[c].lower() for k in _UP_CHAIN))
        cand = [heads[c] - heads[j] for c in order]
        if j in ends:
            cand.append(ends[j])
        cand = [v for v in cand if np.linalg.norm(v) > 1e-9]
        if cand:
            out[j] = cand[0]
        elif parents[j] >= 0:
            out[j] = out[parents[j]] / max(np.linalg.norm(out[parents[j]]), 1e-12) * 0.05
        else:
            out[j] = (0.0, 0.0, 0.1)
    return out


def check_finite(name: str, *arrays: NDArray) -> None:
    for a in arrays:
        if not np.all(np.isfinite(a)):
            raise UserError(f"{name} has NaN or infinite numbers in its animation: re-export it")
