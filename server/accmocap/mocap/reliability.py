"""Per-frame reliability from | |a| - 1 | (DESIGN.md section 2, item 5).

A still sensor reads exactly 1 g; what motion adds tilts the estimate by up to asin(error)
(0.5 g: 30 degrees). Reliability falls linearly from 1 at |a| = 1 g to 0 at
UNRELIABLE_ERROR_G off it; a frame is unreliable below RELIABLE_THRESHOLD.

TypeScript twin: web/src/mocap/reliability.ts (shared/vectors/mocap.reliability).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

UNRELIABLE_ERROR_G = 0.3  # g off 1 g: reliability 0 (up to 17 degrees of tilt error)
RELIABLE_THRESHOLD = 0.5  # reliability below this marks the frame on the timeline (0.15 g)


def accel_error_g(a_g: ArrayLike) -> NDArray[np.float64]:
    """| |a| - 1 | of readings (..., 3) in g."""
    a = np.asarray(a_g, dtype=np.float64)
    return np.abs(np.linalg.norm(a, axis=-1) - 1.0)


def reliability(a_g: ArrayLike) -> NDArray[np.float64]:
    """Reliability 0..1 of readings (..., 3) in g."""
    return np.clip(1.0 - accel_error_g(a_g) / UNRELIABLE_ERROR_G, 0.0, 1.0)


def frame_reliability(a_g: ArrayLike) -> NDArray[np.float64]:
    """Reliability of frames (n, S, 3) of S sensors: the least reliable sensor's."""
    return reliability(a_g).min(axis=-1)
