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

``dtw_pass`` is one pass (anchors from the pins, DTW, the monotone warp; its ends free),
``settle`` repeats it under a resynthesis of the clip while the match improves ("iterate until it
settles"), ``warp_knots`` turns the dense warp into knots, and ``dtw_warp_from_curves`` is the
whole of it from curves on one clock (the browser's entry point). Everything here is pure maths
over arrays; the forward kinematics that resynthesise a clip stay in accmocap.retime.

TypeScript twin: web/src/mocap/dtw.ts (shared/vectors/mocap.dtw).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from accmocap.mocap.smoothing import lowpass_zero_phase

MIN_SPEED = 0.05  # the warp's slowest speed, as a fraction of its mean speed between anchors
BANDS_S = (0.6, 0.25)  # s: the band of the first pass, of later ones
STEP_PENALTY = 0.05  # a step off the diagonal costs this fraction of the mean |measured|
SMOOTH_HZ = 2.0  # Hz, the warp's own low-pass: pace changes slower than steps
MAX_PASSES = 6
SETTLED_S = 0.002  # s on the take's clock: a pass that moves no row more than this settles it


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


def grid_row(t_s: NDArray[np.float64], at_s: float) -> int:
    """The row of the uniform grid t_s nearest to at_s (clamped), halves rounded up."""
    rate = 1.0 / float(np.median(np.diff(t_s)))
    return int(np.clip(math.floor((at_s - float(t_s[0])) * rate + 0.5), 0, len(t_s) - 1))


def _band_rows(t_s: NDArray[np.float64], band_s: float) -> int:
    return max(2, math.floor(band_s / float(np.median(np.diff(t_s))) + 0.5))


def dtw_pass(
    t_s: NDArray[np.float64],
    measured: NDArray[np.float64],
    synthesised: NDArray[np.float64],
    source_t: NDArray[np.float64],
    duration_s: float,
    pins: list[tuple[int, float]],
    band: int,
    step_penalty: float,
    smooth_hz: float,
    ends: tuple[int | None, int | None] = (None, None),
) -> tuple[NDArray[np.float64], int, int]:
    """One pass: ``synthesised`` is the clip's curve shown at ``source_t`` (the current warp, a
    non-decreasing source time per row); the measured curve is aligned to it by banded_dtw, the
    pins (row, source time) as anchors, and the matched source times smoothed to a monotone
    warp. Returns the new warp and the rows where it leaves 0 and reaches duration_s (the ends
    are free: they move with the match, but not before row ``ends[0]`` nor after ``ends[1]``
    where given: where the take is still, the match is arbitrary)."""
    n = len(t_s)
    src = np.asarray(source_t, dtype=np.float64)
    anchors = []
    for r, s in pins:  # the column whose current source time is the pin's
        col = int(np.clip(np.searchsorted(src, s), 0, n - 1))
        anchors.append((r, int(np.clip(col - r, -band, band))))
    offset = banded_dtw(measured, synthesised, band, anchors, step_penalty=step_penalty)
    matched = src[np.clip(np.arange(n) + offset, 0, n - 1)]  # non-decreasing
    r0 = max(int(np.searchsorted(matched, 0.0, "right")) - 1, 0)
    r1 = min(int(np.searchsorted(matched, duration_s, "left")), n - 1)
    if ends[0] is not None:
        r0 = max(r0, ends[0])
    if ends[1] is not None:
        r1 = min(r1, ends[1])
    if r1 - r0 < 2:
        r0, r1 = 0, n - 1
    anchor_src = [(r0, 0.0), (r1, duration_s)] + [(r, s) for r, s in pins if r0 < r < r1]
    return monotone_warp(t_s, matched, anchor_src, smooth_hz), r0, r1


def warp_ends(source_t: NDArray[np.float64], duration_s: float) -> tuple[int, int]:
    """The rows where a dense warp leaves the first frame (its last row at 0) and reaches the
    last (its first row at duration_s)."""
    n = len(source_t)
    r0 = max(int(np.searchsorted(source_t, 0.0, "right")) - 1, 0)
    r1 = min(int(np.searchsorted(source_t, duration_s - 1e-9, "left")), n - 1)
    return r0, r1


def settle(
    t_s: NDArray[np.float64],
    measured: NDArray[np.float64],
    synthesised: NDArray[np.float64],
    source_t: NDArray[np.float64],
    duration_s: float,
    pins: list[tuple[int, float]],
    resynthesise: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    bands_s: tuple[float, ...] = BANDS_S,
    penalty: float = STEP_PENALTY,
    smooth_hz: float = SMOOTH_HZ,
    max_passes: int = MAX_PASSES,
    settled_s: float = SETTLED_S,
    ends: tuple[int | None, int | None] = (None, None),
) -> tuple[NDArray[np.float64], int]:
    """DTW passes until the warp settles: each pass (dtw_pass, band ``bands_s[k]`` for pass k,
    the last one repeated) is kept while the clip resynthesised under it (``resynthesise``:
    source times (N,) -> curves (N, P)) matches the measured curve better (mean |difference|);
    a pass that does not ends the iteration, and so does one that moves no row by more than
    ``settled_s`` on the take's clock. ``penalty`` is the step penalty as a fraction of the mean
    |measured|; ``ends`` as for dtw_pass. Returns the best warp and the passes run."""
    t = np.asarray(t_s, dtype=np.float64)
    m = np.asarray(measured, dtype=np.float64)
    src = np.asarray(source_t, dtype=np.float64).copy()
    synth = np.asarray(synthesised, dtype=np.float64)
    scale = float(np.mean(np.abs(m))) + 1e-9
    best_cost = float(np.mean(np.abs(m - synth)))
    passes = 0
    for k in range(max_passes):
        band = _band_rows(t, bands_s[min(k, len(bands_s) - 1)])
        new, _, _ = dtw_pass(
            t, m, synth, src, duration_s, pins, band, penalty * scale, smooth_hz, ends
        )
        slope = np.maximum(np.gradient(new, t), 1e-3)
        moved = float(np.max(np.abs(new - src) / slope))
        passes += 1
        new_synth = np.asarray(resynthesise(new), dtype=np.float64).reshape(m.shape)
        cost = float(np.mean(np.abs(m - new_synth)))
        if cost >= best_cost:  # a pass that does not match better ends the iteration
            break
        src, synth, best_cost = new, new_synth, cost
        if moved < settled_s:
            break
    return src, passes


def warp_knots(
    t_s: NDArray[np.float64],
    source_t: NDArray[np.float64],
    duration_s: float,
    pins: list[tuple[float, float]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Knots (take_t, source_t) of a dense warp, both strictly increasing: the rows from where
    it leaves 0 to where it reaches duration_s, each pin's own row replaced by the pin exactly,
    and rows that do not advance the source time dropped."""
    t = np.asarray(t_s, dtype=np.float64)
    s = np.asarray(source_t, dtype=np.float64)
    r0, r1 = warp_ends(s, duration_s)
    kt, ks = t[r0 : r1 + 1].copy(), s[r0 : r1 + 1].copy()
    for pt, ps in pins:
        r = grid_row(t, pt) - r0
        if 0 < r < len(kt) - 1:
            kt[r], ks[r] = pt, ps
    keep = ks > np.maximum.accumulate(np.concatenate([[-np.inf], ks[:-1]]))
    return kt[keep], ks[keep]


def dtw_warp_from_curves(
    t_s: NDArray[np.float64],
    measured: NDArray[np.float64],
    synthesised: NDArray[np.float64],
    source_t: NDArray[np.float64],
    duration_s: float,
    pins: list[tuple[float, float]],
    band_s: float,
    resynthesise: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
    penalty: float = STEP_PENALTY,
    smooth_hz: float = SMOOTH_HZ,
    earliest_start_s: float | None = None,
    latest_end_s: float | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """The dtw warp's knots (take_t, source_t) and the passes run, from curves on one clock.

    t_s (N,): a uniform grid on the take's clock; measured (N, P): the take's |a| − 1 per
    sensor there; synthesised (N, P): the clip's |d²x/dt² − g|/g − 1 at the paired points, shown
    at source_t (N,) (the current warp: a non-decreasing source time per row, e.g. the linear or
    smooth warp through the pairs, holding 0 before and duration_s after); pins: (take time,
    source time) hard anchors; band_s: how far (s) the match may stray from the current warp.
    Without ``resynthesise`` one pass; with it, passes until it settles (``settle``, the first
    band band_s, later ones BANDS_S[1:] capped at band_s)."""
    t = np.asarray(t_s, dtype=np.float64)
    m = np.asarray(measured, dtype=np.float64)
    c = np.asarray(synthesised, dtype=np.float64)
    if m.ndim == 1:
        m, c = m[:, None], c[:, None]
    src = np.asarray(source_t, dtype=np.float64)
    pin_rows = [(grid_row(t, pt), ps) for pt, ps in sorted(pins)]
    ends = (
        None if earliest_start_s is None else grid_row(t, earliest_start_s),
        None if latest_end_s is None else grid_row(t, latest_end_s),
    )
    if resynthesise is None:
        scale = float(np.mean(np.abs(m))) + 1e-9
        band = _band_rows(t, band_s)
        dense, _, _ = dtw_pass(
            t, m, c, src, duration_s, pin_rows, band, penalty * scale, smooth_hz, ends
        )
        passes = 1
    else:
        bands = (band_s, *(min(b, band_s) for b in BANDS_S[1:]))
        dense, passes = settle(
            t, m, c, src, duration_s, pin_rows, resynthesise, bands, penalty, smooth_hz, ends=ends
        )
    kt, ks = warp_knots(t, dense, duration_s, pins)
    return kt, ks, passes
