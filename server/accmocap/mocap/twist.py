"""Twist keys: the rotation about the global vertical that a person keys per joint
(DESIGN.md section 2, item 3), interpolated between keys.

Keys are (t_s, twist_rad). Angles are unwrapped key to key (each step taken the short way, so a
key at 179 degrees followed by one at -179 turns 2 degrees, not 358), then interpolated by a
Catmull-Rom cubic (non-uniform tangents: continuous velocity, no jumps), held constant before the
first key and after the last, and wrapped back to [-pi, pi).

TypeScript twin: web/src/mocap/twist.ts (shared/vectors/mocap.twist_at).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def wrap_rad(x: ArrayLike) -> NDArray[np.float64]:
    """Angles to [-pi, pi)."""
    x = np.asarray(x, dtype=np.float64)
    return x - 2.0 * np.pi * np.floor((x + np.pi) / (2.0 * np.pi))


def unwrap_keys(key_rad: ArrayLike) -> NDArray[np.float64]:
    """Each key moved by whole turns to within pi of the one before."""
    k = np.asarray(key_rad, dtype=np.float64).copy()
    for i in range(1, k.size):
        k[i] = k[i - 1] + wrap_rad(k[i] - k[i - 1])
    return k


def twist_at(key_t_s: ArrayLike, key_rad: ArrayLike, t_s: ArrayLike) -> NDArray[np.float64]:
    """Twist in radians at times t_s from keys sorted by time (no keys: 0)."""
    kt = np.asarray(key_t_s, dtype=np.float64).reshape(-1)
    t = np.asarray(t_s, dtype=np.float64)
    if kt.size == 0:
        return np.zeros_like(t)
    kv = unwrap_keys(key_rad)
    n = kt.size
    if n == 1:
        return wrap_rad(np.full_like(t, kv[0]))
    # tangents (rad/s): one-sided at the ends, centred inside
    m = np.empty(n)
    m[0] = (kv[1] - kv[0]) / (kt[1] - kt[0])
    m[-1] = (kv[-1] - kv[-2]) / (kt[-1] - kt[-2])
    m[1:-1] = (kv[2:] - kv[:-2]) / (kt[2:] - kt[:-2])
    i = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, n - 2)
    h = kt[i + 1] - kt[i]
    s = np.clip((t - kt[i]) / h, 0.0, 1.0)
    s2, s3 = s * s, s * s * s
    value = (
        (2 * s3 - 3 * s2 + 1) * kv[i]
        + (s3 - 2 * s2 + s) * h * m[i]
        + (-2 * s3 + 3 * s2) * kv[i + 1]
        + (s3 - s2) * h * m[i + 1]
    )
    return wrap_rad(value)
