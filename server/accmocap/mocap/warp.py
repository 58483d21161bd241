"""Time warps for retiming: take time -> source (animation) time (DESIGN.md section 2 item 6).

A warp is given by knots (take_t, source_t), both strictly increasing, the first and last being
the two pinned ends; outside them it holds the end (the first or last pose):
- ``linear``: piecewise linear between the knots (the paper's redistribution of keys);
- ``smooth``: the monotone cubic through the knots (PCHIP, Fritsch–Carlson with scipy's end
  conditions): no jump in speed at a pair, never running backwards.
The ``dtw`` warp (dtw.py) is dense: knots at every frame, evaluated with ``linear``.

TypeScript twin: web/src/mocap/warp.ts (shared/vectors/mocap.warp).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import PchipInterpolator

WarpMethod = Literal["linear", "smooth", "dtw"]
METHODS: tuple[str, ...] = ("linear", "smooth", "dtw")


def check_knots(take_t: ArrayLike, source_t: ArrayLike) -> tuple[NDArray, NDArray]:
    """The knots as arrays; ValueError unless there are two or more, strictly increasing."""
    t = np.asarray(take_t, dtype=np.float64)
    s = np.asarray(source_t, dtype=np.float64)
    if t.shape != s.shape or t.ndim != 1 or t.size < 2:
        raise ValueError(
            "a warp needs at least two knots (its two ends), as many take as source times"
        )
    if not (np.all(np.diff(t) > 0) and np.all(np.diff(s) > 0)):
        raise ValueError(
            "the warp's pairs cross or coincide: take and source times must both increase"
        )
    return t, s


def linear_warp(take_t: ArrayLike, source_t: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Source times at take times t: piecewise linear through the knots, ends held."""
    kt, ks = check_knots(take_t, source_t)
    return np.interp(np.asarray(t, dtype=np.float64), kt, ks)


def smooth_warp(take_t: ArrayLike, source_t: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Source times at take times t: the monotone cubic (PCHIP) through the knots, ends held."""
    kt, ks = check_knots(take_t, source_t)
    tt = np.clip(np.asarray(t, dtype=np.float64), kt[0], kt[-1])
    return np.asarray(PchipInterpolator(kt, ks)(tt), dtype=np.float64)


def evaluate_warp(
    method: str, take_t: ArrayLike, source_t: ArrayLike, t: ArrayLike
) -> NDArray[np.float64]:
    """``smooth`` through the knots, or ``linear`` (the paper's, and a dense dtw warp's)."""
    if method == "smooth":
        return smooth_warp(take_t, source_t, t)
    return linear_warp(take_t, source_t, t)
