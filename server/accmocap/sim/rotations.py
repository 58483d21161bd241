"""Small rotation helpers shared by the motions (matrices act on column vectors)."""

from __future__ import annotations

import numpy as np

G_HAT_GLOBAL = np.array([0.0, 0.0, -1.0])  # DESIGN.md section 2: gravity's direction, z up
G_MPS2 = 9.80665  # m/s^2 per g


def random_unit_vectors(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Uniform directions on the sphere, shape (*shape, 3)."""
    v = rng.standard_normal((*shape, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_rotations(rng: np.random.Generator, count: int) -> np.ndarray:
    """Uniform random rotation matrices, (count, 3, 3) (QR of a Gaussian, sign-fixed)."""
    out = np.empty((count, 3, 3))
    for i in range(count):
        q, r = np.linalg.qr(rng.standard_normal((3, 3)))
        q = q * np.sign(np.diag(r))
        if np.linalg.det(q) < 0:
            q[:, 0] = -q[:, 0]
        out[i] = q
    return out


def slerp_unit(v0: np.ndarray, v1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Great-circle interpolation of unit vectors (..., 3) by fraction s (...)."""
    dot = np.clip(np.sum(v0 * v1, axis=-1), -1.0, 1.0)
    omega = np.arccos(dot)
    sin_omega = np.sin(omega)
    small = sin_omega < 1e-9
    safe = np.where(small, 1.0, sin_omega)
    w0 = np.where(small, 1.0 - s, np.sin((1.0 - s) * omega) / safe)
    w1 = np.where(small, s, np.sin(s * omega) / safe)
    out = w0[..., None] * v0 + w1[..., None] * v1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def smoothstep(u: np.ndarray) -> np.ndarray:
    """0 -> 1 with zero slope and curvature at both ends (quintic), for transitions."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (u * (6.0 * u - 15.0) + 10.0)


def rot_x(angle_rad: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2
    )


def rot_y(angle_rad: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2
    )


def rot_z(angle_rad: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2
    )
