"""Orientation of a limb from its gravity reading, and the twist only a person can supply
(DESIGN.md section 2, item 3).

``a_limb = R_limb_from_sensor @ a_sensor``; R_global_from_limb is the shortest rotation taking
a_limb to g = (0, 0, -1): axis a_limb x g, angle the angle between them. Written as
``cos(t) I + sin(t) [n]x + (1 - cos(t)) n n^T`` with the axis n = (-u_y, u_x, 0) / |(u_x, u_y)|
(u = a_limb / |a_limb|), which has no 1 / (1 + cos) and so stays exact up to the antipode; at the
antipode itself (u = (0, 0, 1): any horizontal axis is shortest) n = (1, 0, 0), which keeps the
bone's heading where it was at rest instead of flipping it. A zero reading has no direction: the
identity (the rest pose); its reliability (accmocap.mocap.reliability) is 0.

The twist about the global vertical is unobservable: ``Rz(twist) @ R_global_from_limb``.

TypeScript twin: web/src/mocap/orientation.ts (shared/vectors/mocap.global_from_limb).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def limb_reading(R_limb_from_sensor: ArrayLike, a_sensor: ArrayLike) -> NDArray[np.float64]:
    """a_limb = R_limb_from_sensor . a_sensor for readings (..., 3)."""
    R = np.asarray(R_limb_from_sensor, dtype=np.float64)
    return np.asarray(a_sensor, dtype=np.float64) @ R.T


def rot_z(theta_rad: ArrayLike) -> NDArray[np.float64]:
    """Rotation about the global vertical, (..., 3, 3)."""
    t = np.asarray(theta_rad, dtype=np.float64)
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(t.shape + (3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    return out


def global_from_limb(a_limb: ArrayLike, twist_rad: ArrayLike = 0.0) -> NDArray[np.float64]:
    """R_global_from_limb, (..., 3, 3), from readings a_limb (..., 3) (any unit) and the twist
    about the global vertical (radians, broadcast against a_limb's leading shape). Its first
    column is the bone's direction in the global frame."""
    a = np.asarray(a_limb, dtype=np.float64)
    if a.shape[-1:] != (3,):
        raise ValueError(f"global_from_limb needs xyz triples, shape (..., 3); got {a.shape}")
    # scale by the largest component first: |a| of a tiny vector would underflow
    big = np.max(np.abs(a), axis=-1)
    zero = big == 0.0
    a = a / np.where(zero, 1.0, big)[..., None]
    norm = np.linalg.norm(a, axis=-1)
    u = a / np.where(zero, 1.0, norm)[..., None]
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    s = np.hypot(ux, uy)  # sin of the angle to g
    c = -uz  # cos of the angle to g
    at_pole = s == 0.0
    s_safe = np.where(at_pole, 1.0, s)
    nx = np.where(at_pole, 1.0, -uy / s_safe)
    ny = np.where(at_pole, 0.0, ux / s_safe)
    c = np.where(zero, 1.0, c)
    s = np.where(zero, 0.0, s)
    k = 1.0 - c
    R = np.empty(a.shape[:-1] + (3, 3))
    R[..., 0, 0] = c + k * nx * nx
    R[..., 0, 1] = k * nx * ny
    R[..., 0, 2] = s * ny
    R[..., 1, 0] = k * nx * ny
    R[..., 1, 1] = c + k * ny * ny
    R[..., 1, 2] = -s * nx
    R[..., 2, 0] = -s * ny
    R[..., 2, 1] = s * nx
    R[..., 2, 2] = c
    twist = np.asarray(twist_rad, dtype=np.float64)
    if np.any(twist != 0.0):
        R = rot_z(np.broadcast_to(twist, R.shape[:-2])) @ R
    return R
