"""Automatic pairing of the animation's peaks with the take's (DESIGN.md section 5, retiming).

The animation's peaks are first placed on the take's clock by the current warp (``anim_t``);
then an order-preserving alignment (dynamic programming, like aligning two sequences) picks
the set of pairs with the largest total score, so pairs never cross. A pair scores
``(1 − |Δt| / tolerance) · (1/2 + 1/2 · min(ra, rb) / max(ra, rb))`` (ra, rb: each peak's
prominence over its own track's largest) and is allowed only while |Δt| < tolerance.
``merge_pins`` then lets the user's pins override: a proposal that would cross a pin, or
that comes closer than ``min_gap_s`` to one on either clock, is dropped.

TypeScript twin: web/src/mocap/pairs.ts (shared/vectors/mocap.propose_pairs).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def _relative(p: np.ndarray) -> np.ndarray:
    top = float(p.max()) if p.size else 0.0
    return p / top if top > 0 else np.ones_like(p)


def propose_pairs(
    take_t: ArrayLike,
    take_prominence: ArrayLike,
    anim_t: ArrayLike,
    anim_prominence: ArrayLike,
    tolerance_s: float,
) -> list[tuple[int, int]]:
    """Pairs (take peak index, animation peak index), both increasing. Times increasing."""
    ta = np.asarray(take_t, dtype=np.float64)
    tb = np.asarray(anim_t, dtype=np.float64)
    ra = _relative(np.asarray(take_prominence, dtype=np.float64))
    rb = _relative(np.asarray(anim_prominence, dtype=np.float64))
    n, m = ta.size, tb.size
    if n == 0 or m == 0:
        return []
    dt = np.abs(ta[:, None] - tb[None, :])
    similar = 0.5 + 0.5 * np.minimum(ra[:, None], rb[None, :]) / np.maximum(
        ra[:, None], rb[None, :]
    )
    w = (1.0 - dt / tolerance_s) * similar
    valid = dt < tolerance_s
    # S[i, j]: best score of take peaks < i with animation peaks < j
    S = np.zeros((n + 1, m + 1))
    for i in range(1, n + 1):
        match = np.where(valid[i - 1], S[i - 1, :-1] + w[i - 1], -np.inf)
        row = np.maximum(S[i - 1, 1:], match)
        S[i, 1:] = np.maximum.accumulate(np.maximum(row, S[i, 0]))
    pairs: list[tuple[int, int]] = []
    i, j = n, m
    while i > 0 and j > 0:
        if valid[i - 1, j - 1] and S[i, j] == S[i - 1, j - 1] + w[i - 1, j - 1]:
            pairs.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif S[i, j] == S[i - 1, j]:
            i -= 1
        else:
            j -= 1
    return pairs[::-1]


def merge_pins(
    proposed: list[tuple[float, float]],
    pins: list[tuple[float, float]],
    min_gap_s: float,
) -> list[tuple[float, float, bool]]:
    """(take_t, source_t, pinned) sorted by take time: every pin, and the proposals that neither
    cross a pin nor come within min_gap_s of one (on the take's or the source's clock)."""
    pins_sorted = sorted(pins)
    out = [(t, s, True) for t, s in pins_sorted]
    for t, s in proposed:
        ok = True
        for pt, ps in pins_sorted:
            if abs(t - pt) < min_gap_s or abs(s - ps) < min_gap_s or (t - pt) * (s - ps) <= 0:
                ok = False
                break
        if ok:
            out.append((t, s, False))
    out.sort(key=lambda p: p[0])
    return out
