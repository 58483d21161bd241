"""Chain positions: joints add ``length . direction`` down the skeleton (DESIGN.md section 2,
item 4). Each bone is measured on its own, so errors never accumulate along the chain.

A bone starts at its parent's end (or at the root for a bone without a parent) plus an offset
given in the parent's limb frame (the shoulders sit to either side of the torso's top), and ends
``length_m`` along its own limb x axis (the first column of R_global_from_limb).

TypeScript twin: web/src/mocap/chain.ts (shared/vectors/mocap.chain_positions).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray


def chain_positions(
    R_global_from_limb: ArrayLike,
    parents: Sequence[int],
    length_m: ArrayLike,
    offset_m: ArrayLike,
    root_m: ArrayLike = (0.0, 0.0, 0.0),
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(start, end) positions (..., B, 3) in metres of B bones with rotations (..., B, 3, 3).

    ``parents[i] < i`` (or -1 for a root bone); ``offset_m`` (B, 3) in the parent's limb frame
    (in the global frame for a root bone)."""
    R = np.asarray(R_global_from_limb, dtype=np.float64)
    L = np.asarray(length_m, dtype=np.float64).reshape(-1)
    off = np.asarray(offset_m, dtype=np.float64).reshape(-1, 3)
    root = np.asarray(root_m, dtype=np.float64).reshape(3)
    B = len(parents)
    if R.shape[-3:] != (B, 3, 3) or L.size != B or off.shape[0] != B:
        raise ValueError(f"chain_positions: {B} bones need R (..., {B}, 3, 3), lengths, offsets")
    start = np.empty(R.shape[:-2] + (3,))
    end = np.empty_like(start)
    for i, p in enumerate(parents):
        if p >= i:
            raise ValueError(f"bone {i}: its parent ({p}) must come before it")
        if p < 0:
            start[..., i, :] = root + off[i]
        else:
            start[..., i, :] = end[..., p, :] + R[..., p, :, :] @ off[i]
        end[..., i, :] = start[..., i, :] + L[i] * R[..., i, :, 0]
    return start, end
