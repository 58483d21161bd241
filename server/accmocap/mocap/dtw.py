"""Constrained dynamic time warping of two curves on one clock (DESIGN.md section 5, retiming).

``banded_dtw(measured, synthesised, band, anchors)`` aligns two multichannel curves sampled on
the same grid (the take's clock): row i of the measured curve is matched to column
k(i) = i + offset(i) of the synthesised one. Every row advances by one and the column by 0, 1
or 2 (a local speed between 0 and 2 times the current warp's; a step other than 1 costs
``step_penalty``), so the path is a function of the row, found in one vectorised pass per row
over the band |offset| <= band. Anchors (row, offset) are hard: the path must pass there (the
user's pins); without one at either end, that end is free within the band. The cost of a cell is the sum over channels of |m − c|.

``monotone_warp`` turns the matched source times into a strictly increasing warp: the
increments are low-passed, kept above a small positive speed, and rescaled between
consecutive anchors so every anchor holds exactly.

Python only for now: the browser proposes pairs (pairs.ts) and draws linear/smooth warps.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from accmocap.mocap.smoothing import lowpass_zero_phase

MIN_SPEED = 0.05  # the warp's slowest speed, as a fraction of its mean speed between anchors


def banded_dtw(
    measured: NDArray[np.float64],
    synthesised: NDArray[np.float64],
    band: int,
    anchors: list[tuple[int, int]],
    step_penalty: float = 0.0,
) -> NDArray[np.int64]:
    """offset (N,) of the best path over all N rows; measured, synthesised: (N, P).

    The path passes through every anchor (row, offset); where the first row (or the last) is
    not an anchor, the path may start (end) at any offset in the band."""
    m = np.asarray(measured, dtype=np.float64)
    c = np.asarray(synthesised, dtype=np.float64)
    if m.ndim == 1:
        m, c = m[:, None], c[:, None]
    n = m.shape[0]
    width = 2 * band + 1
    offsets = np.arange(-band, band + 1)
    cols = np.arange(n)[:, None] + offsets[None, :]
    inside = (cols >= 0) & (cols < n)
    cost = np.zeros((n, width))
    for j in range(m.shape[1]):
        cost += np.abs(m[:, j, None] - c[np.clip(cols, 0, n - 1), j])
    cost[~inside] = np.inf
    forced = {int(r): int(o) for r, o in anchors}
    if any(abs(o) > band for o in forced.values()):
        raise ValueError("an anchor lies outside the band")
    # D[r, o]: the cheapest path to row r, offset o; kept whole, so the backtrack recomputes
    # each choice instead of storing it (a few cheap ufuncs per row: 10 minutes in ~0.5 s)
    D = np.empty((n, width))
    D[0] = cost[0]
    if 0 in forced:
        D[0, np.arange(width) != forced[0] + band] = np.inf
    up = np.full(width, np.inf)  # D[r - 1, o + 1] + penalty: the column stood still
    down = np.full(width, np.inf)  # D[r - 1, o - 1] + penalty: the column jumped two
    for r in range(1, n):
        prev = D[r - 1]
        np.add(prev[1:], step_penalty, out=up[:-1])
        np.add(prev[:-1], step_penalty, out=down[1:])
        row = D[r]
        np.minimum(prev, up, out=row)
        np.minimum(row, down, out=row)
        row += cost[r]
        o = forced.get(r)
        if o is not None:
            keep = row[o + band]
            row[:] = np.inf
            row[o + band] = keep
    if not np.isfinite(D[-1]).any():
        raise ValueError("the anchors cannot be joined within the band")
    o = int(np.argmin(D[-1])) - band
    out = np.empty(n, dtype=np.int64)
    for r in range(n - 1, 0, -1):
        out[r] = o
        prev = D[r - 1]
        k = o + band
        same = prev[k]
        stood = prev[k + 1] + step_penalty if k + 1 < width else np.inf
        jumped = prev[k - 1] + step_penalty if k > 0 else np.inf
        if stood < same and stood <= jumped:
            o += 1
        elif jumped < same and jumped < stood:
            o -= 1
    out[0] = o
    return out


def monotone_warp(
    t_s: NDArray[np.float64],
    source_t: NDArray[np.float64],
    anchors: list[tuple[int, float]],
    smooth_hz: float,
) -> NDArray[np.float64]:
    """A strictly increasing warp through the anchors (row, source time), close to source_t.

    Rows before the first and after the last anchor hold the anchor's source time.
    """
    t = np.asarray(t_s, dtype=np.float64)
    s = np.asarray(source_t, dtype=np.float64).copy()
    anchors = sorted(anchors)
    frame_hz = 1.0 / float(np.median(np.diff(t)))
    first, last = anchors[0][0], anchors[-1][0]
    seg = slice(first, last + 1)
    if smooth_hz > 0 and last - first > 12:
        s[seg] = lowpass_zero_phase(s[seg], min(smooth_hz, 0.45 * frame_hz), frame_hz)
    out = np.empty_like(s)
    out[: first + 1] = anchors[0][1]
    out[last:] = anchors[-1][1]
    for (a, sa), (b, sb) in itertools.pairwise(anchors):
        if b <= a:
            continue
        steps = np.diff(s[a : b + 1])
        mean = (sb - sa) / (b - a)
        steps = np.maximum(steps, MIN_SPEED * mean)
        steps *= (sb - sa) / steps.sum()
        out[a] = sa
        out[a + 1 : b + 1] = sa + np.cumsum(steps)
        out[b] = sb
    return out
