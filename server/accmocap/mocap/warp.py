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


def through_ends(
    take_t: ArrayLike, source_t: ArrayLike, dense_t: ArrayLike, dense_s: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Knots (take_t, source_t) — the span's two ends and the pairs between — whose two end
    pieces, from an end to the nearest pair, follow a dense warp's shape instead (the dtw warp
    that found the span and placed the pairs): no pair says how the take gets from its span's
    end to its first (last) pair, and a straight line there is the uniform stretch's mistake
    where a performer eases in from rest (or out to it). Between the pairs the knots are kept.
    An end piece is the dense warp's knots strictly between the end and the pair, their source
    times scaled about the end (s0 + (d - s0) (s1 - s0) / (d(t1) - s0), d(t1) the dense warp at
    the pair, numpy.interp) so the piece meets the pair without a kink of its own; a scale
    keeps the dense warp's order and its speed 0 where it eases. With no pair between the
    ends, or a dense warp that has not left the end by the pair, that end as it is."""
    kt, ks = check_knots(take_t, source_t)
    if kt.size < 3:
        return kt, ks
    dt, ds = check_knots(dense_t, dense_s)
    out_t, out_s = [kt[:1]], [ks[:1]]
    head = (dt > kt[0]) & (dt < kt[1])
    d1 = float(np.interp(kt[1], dt, ds))
    if d1 > ks[0] and head.any():
        out_t.append(dt[head])
        out_s.append(ks[0] + (ds[head] - ks[0]) * ((ks[1] - ks[0]) / (d1 - ks[0])))
    out_t.append(kt[1:-1])
    out_s.append(ks[1:-1])
    tail = (dt > kt[-2]) & (dt < kt[-1])
    db = float(np.interp(kt[-2], dt, ds))
    if db < ks[-1] and tail.any():
        out_t.append(dt[tail])
        out_s.append(ks[-1] - (ks[-1] - ds[tail]) * ((ks[-1] - ks[-2]) / (ks[-1] - db)))
    out_t.append(kt[-1:])
    out_s.append(ks[-1:])
    t, s = np.concatenate(out_t), np.concatenate(out_s)
    keep = [0]  # each knot after the last one kept on both clocks (the guard of an odd warp)
    for i in range(1, t.size):
        if t[i] > t[keep[-1]] and s[i] > s[keep[-1]]:
            keep.append(i)
    return t[keep], s[keep]
