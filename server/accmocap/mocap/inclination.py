"""Inclination of a limb: the angle between its gravity reading and ĝ = (0, 0, -1).

DESIGN.md section 2, item 3. The paper's eq. (2), atan2(sqrt(ax² + ay²), az), is the angle from
+z; in the paper's own sign convention (a static sensor reads the direction of gravity) the angle
to ĝ is atan2(sqrt(ax² + ay²), -az): 0° when a_limb = ĝ, 180° when a_limb = -ĝ, 90° when
horizontal. The length of a does not matter. A zero vector has no direction: NaN.

TypeScript twin: web/src/mocap/inclination.ts; both are held to shared/vectors/mocap.inclination_deg.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def inclination_deg(a: ArrayLike) -> NDArray[np.float64]:
    """Inclination in degrees of readings ``a`` of shape (..., 3), any unit; shape (...)."""
    a = np.asarray(a, dtype=np.float64)
    if a.shape[-1:] != (3,):
        raise ValueError(f"inclination_deg needs xyz triples, shape (..., 3); got {a.shape}")
    horizontal = np.hypot(a[..., 0], a[..., 1])
    angle_deg = np.degrees(np.arctan2(horizontal, -a[..., 2]))
    return np.where((horizontal == 0) & (a[..., 2] == 0), np.nan, angle_deg)
