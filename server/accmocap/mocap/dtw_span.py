"""Where the clip plays on the take, and the best of several dtw starts (DESIGN.md section 5).

The part of `accmocap retime`'s dtw that comes before and around dtw_polish, as pure maths over
arrays and a resynthesis callback, so the page makes the same choices:

- ``find_spans``: the uniform stretches (start, end) that map the clip onto the part of the
  take it was acted in, by pattern searches on (start, end) from several guesses (the curves'
  active parts), judged on activity envelopes (the plain cost rewards a too-slow stretch);
- ``still_ends``: where the take is still before (after) its motion and the clip moves at its
  start (end), the clip may not play there;
- ``best_of_starts``: polished_dtw_warp from the stretch over each span (the first also tried
  from the warp through the pairs), the warp that matches best kept.

The clip's own activity comes in as ``clip_curves`` (M, P): its specific force − 1 at the
paired points on its own key clock (key_hz), which needs no warp.

TypeScript twin: web/src/mocap/dtwSpan.ts (shared/vectors/mocap.dtw_span).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from accmocap.mocap.dtw import warp_knots
from accmocap.mocap.dtw_polish import (
    ACTIVE_HZ,
    LONG_TAKE_S,
    WarpProblem,
    eased_integral,
    polished_dtw_warp,
    soft_clip,
)
from accmocap.mocap.smoothing import lowpass_zero_phase

ACTIVE_FRACTION = 0.15  # of the envelope's 95th percentile: where a curve is active
STILL_FRACTION = 0.005  # still_ends: of the 95th percentile of |a| - 1: a take still there
# ... and beside its motion, s: none. The take is still once the clip has ended (on the bench
# the clip's last key is reached 0-0.23 s before the take goes still, never after); with 0.1 s
# the warp could crawl on past the truth's end (bench seeds 1-4: walk 3x s2 p95 83 -> 38 ms,
# failing cases 5 -> 4, all frames p95 61 -> 58 ms)
END_MARGIN_S = 0.0
CLIP_EDGE_S = 0.1  # s: the clip "moves at its start (end)" when it does within this
DTW_STARTS = 3  # spans tried (and the take's motion), the best kept
MIN_SPAN_S = 0.2  # s, the shortest stretch tried
DISTINCT_S = 0.1  # s: spans closer than this (start and end summed) are one


def active_span(
    x: NDArray[np.float64], t: NDArray[np.float64], rate_hz: float
) -> tuple[float, float]:
    """The first and last time the activity envelope of x is above ACTIVE_FRACTION of its
    95th percentile (all of t where it never is)."""
    env = lowpass_zero_phase(np.abs(x), min(ACTIVE_HZ, 0.45 * rate_hz), rate_hz)
    on = np.flatnonzero(env > ACTIVE_FRACTION * np.percentile(env, 95))
    if on.size == 0:
        return float(t[0]), float(t[-1])
    return float(t[on[0]]), float(t[on[-1]])


def uniform(prob: WarpProblem, start_s: float, end_s: float) -> NDArray[np.float64]:
    """The uniform stretch of the clip over [start_s, end_s] (not clamped: resynthesis holds)."""
    return (prob.t - start_s) * (prob.duration_s / (end_s - start_s))


def span_cost(
    prob: WarpProblem, env_m: NDArray[np.float64], source_t: NDArray[np.float64]
) -> float:
    """How well the activity envelopes agree: blind to peaks a little apart (a uniform stretch
    cannot place them), not to the level of activity, which goes with the speed squared."""
    return float(np.mean(np.abs(env_m - prob.envelope(prob.synthesise(source_t)))))


def pattern_search(
    prob: WarpProblem, env_m: NDArray[np.float64], start: float, end: float
) -> tuple[float, float, float]:
    """(cost, start, end) of the best uniform stretch near (start, end), steps halving."""
    best = span_cost(prob, env_m, uniform(prob, start, end))
    step = max(0.1 * (end - start), 0.05)
    while step > (0.02 if prob.long else 0.004):
        moved = False
        for ds, de in ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, 1), (-1, 1), (1, -1)):
            s2, e2 = start + ds * step, end + de * step
            if e2 - s2 < MIN_SPAN_S:
                continue
            c = span_cost(prob, env_m, uniform(prob, s2, e2))
            if c < best:
                best, start, end, moved = c, s2, e2, True
                break
        if not moved:
            step /= 2
    return best, start, end


def find_spans(
    prob: WarpProblem, clip_curves: NDArray[np.float64], key_hz: float
) -> list[tuple[float, float]]:
    """(start, end) on the take's clock of the uniform stretches that best fit the take, from
    several first guesses, best first. clip_curves (M, P): the clip's curves on its own clock
    (key_hz, first key at 0)."""
    S = prob.duration_s
    acc = np.asarray(clip_curves, dtype=np.float64).reshape(len(clip_curves), -1).sum(axis=1)
    key_t = np.arange(len(acc)) / key_hz
    sa0, sa1 = active_span(acc, key_t, key_hz)
    ta0, ta1 = active_span(prob.measured.sum(axis=1), prob.t, prob.rate_hz)
    first, last = float(prob.t[0]), float(prob.t[-1])
    guesses = [(first, last), (ta0, ta1), (first, ta1), (ta0, last)]
    if prob.long:
        guesses = guesses[:1]
    if sa1 - sa0 > 0.1 * S and ta1 > ta0:
        rate = (sa1 - sa0) / (ta1 - ta0)  # source s per take s
        guesses.insert(0, (ta0 - sa0 / rate, ta1 + (S - sa1) / rate))
        if prob.long:
            guesses = guesses[:1]
    if prob.long:  # the activity's guess: a long take's ends are a small part of it, and the
        # dtw passes move them (free ends); each search step costs a whole take's synthesis
        return [(max(a, first), min(b, last)) for a, b in guesses if b - a >= MIN_SPAN_S] or [
            (first, last)
        ]
    env_m = prob.envelope(prob.measured)
    found = sorted(pattern_search(prob, env_m, a, b) for a, b in guesses if b - a >= MIN_SPAN_S)
    if not found:
        return [(first, last)]
    spans: list[tuple[float, float]] = []
    for _, a, b in found:  # several starts, best first: the cost has local minima
        if all(abs(a - a2) + abs(b - b2) > DISTINCT_S for a2, b2 in spans):
            spans.append((max(a, first), min(b, last)))
    return spans


def moving_rows(measured: NDArray[np.float64]) -> tuple[int, int] | None:
    """The first and last row where the take moves: |a| - 1 (summed over the pairs) above
    STILL_FRACTION of its 95th percentile."""
    x = np.abs(np.asarray(measured, dtype=np.float64).reshape(len(measured), -1).sum(axis=1))
    on = np.flatnonzero(x > STILL_FRACTION * np.percentile(x, 95))
    return (int(on[0]), int(on[-1])) if on.size else None


def still_ends(
    prob: WarpProblem, clip_curves: NDArray[np.float64], key_hz: float
) -> tuple[int | None, int | None]:
    """The earliest row the warp may leave the clip's first frame and the latest it may reach
    its last: where the take is still before (after) its motion and the clip moves at its start
    (end), the clip cannot play there; a match there is arbitrary (still against a clip crawling
    through its end, whose accelerations fade with the speed squared, costs little), and DTW
    let the walk's last second crawl on a second past the take's end. Still: below
    STILL_FRACTION of the 95th percentile of |a| - 1 (summed over the pairs), END_MARGIN_S
    beside it. None where a side has no such stillness."""
    n = len(prob.t)
    moves = moving_rows(prob.measured)
    if moves is None:
        return None, None
    c = np.asarray(clip_curves, dtype=np.float64).reshape(len(clip_curves), -1)
    acc = np.abs(c).sum(axis=1)
    edge = max(1, round(CLIP_EDGE_S * key_hz))
    moving = STILL_FRACTION * np.percentile(acc, 95)
    margin = round(END_MARGIN_S * prob.rate_hz)
    lo = moves[0] - margin
    hi = moves[1] + margin
    start = lo if lo > 0 and acc[:edge].max() > moving else None
    end = hi if hi < n - 1 and acc[-edge:].max() > moving else None
    return start, end


def plan_starts(
    prob: WarpProblem,
    clip_curves: NDArray[np.float64],
    key_hz: float,
    pins: list[tuple[float, float]],
    pin_gap_s: float = 0.1,
) -> tuple[list[tuple[float, float]], tuple[int | None, int | None]]:
    """The spans to start dtw from (find_spans, each widened to hold the pins, and one more:
    the take's motion) and the end rows (still_ends; a user's pin overrides: the clip plays
    where a pin says it does)."""
    from accmocap.mocap.dtw import grid_row

    pins = sorted(pins)
    spans = find_spans(prob, clip_curves, key_hz)
    if pins:  # every span holds the pins (a pin past a span's end made its knots cross)
        first, last = pins[0][0] - pin_gap_s, pins[-1][0] + pin_gap_s
        spans = [(min(a, first), max(b, last)) for a, b in spans]
    lo, hi = still_ends(prob, clip_curves, key_hz)
    if pins:
        rows = [grid_row(prob.t, t) for t, _ in pins]
        lo = None if lo is None else min(lo, min(rows) - 1)
        hi = None if hi is None else max(hi, max(rows) + 1)
    moves = moving_rows(prob.measured)
    if moves is not None and not prob.long:  # one more start: the take's motion
        a, b = float(prob.t[moves[0]]), float(prob.t[moves[1]])
        if b - a >= MIN_SPAN_S and all(abs(a - a2) + abs(b - b2) > DISTINCT_S for a2, b2 in spans):
            spans = [*spans[:DTW_STARTS], (a, b)]
    return spans, (lo, hi)


def _stretch(
    prob: WarpProblem, a: float, b: float, pins: list[tuple[float, float]]
) -> NDArray[np.float64]:
    """The stretch of the clip over [a, b], through the pins inside (the monotone cubic through
    them, as warp.smooth_warp; linear without)."""
    from accmocap.mocap.warp import evaluate_warp

    inside = [(t, s) for t, s in pins if a < t < b]
    kt = np.array([a] + [t for t, _ in inside] + [b])
    ks = np.array([0.0] + [s for _, s in inside] + [prob.duration_s])
    return evaluate_warp("smooth" if pins else "linear", kt, ks, prob.t)


EASES_S = (1.0,)  # s: the eases tried at both ends of the first span (eased_stretch)


def eased_stretch(prob: WarpProblem, a: float, b: float, ease_s: float) -> NDArray[np.float64]:
    """The stretch of the clip over [a, b] with each end where the clip moves (``prob.eases``)
    eased from (to) rest over ease_s (dtw_polish.eased_integral: the speed rises from 0 over
    ease_s centred on a, and falls so around b), the straight part unchanged: the clip leaves
    its first frame ease_s / 2 before a; the eased end comes to rest ``prob.rest_beyond_s`` past
    the clip's end (and holds the end from where it reaches it). Not clamped."""
    S = prob.duration_s
    v = S / (b - a)
    w = min(ease_s, b - a)
    t = prob.t
    head = v * w * eased_integral((t - (a - 0.5 * w)) / w) if prob.eases[0] else v * (t - a)
    d = prob.rest_beyond_s
    tail = (
        np.minimum(S + d - v * w * eased_integral(((b + 0.5 * w + d / v) - t) / w), S)
        if prob.eases[1]
        else v * (t - a)
    )
    return np.where(t < 0.5 * (a + b), head, tail)


def best_of_starts(
    prob: WarpProblem,
    spans: list[tuple[float, float]],
    pins: list[tuple[float, float]],
    through_pairs: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int, tuple[float, float]]:
    """The dtw warp's knots (take_t, source_t), its DTW passes and the span it started from:
    polished_dtw_warp from the stretch over each of the first DTW_STARTS + 1 spans (one for a
    long take; through the pins, which are hard), the first also from ``through_pairs`` (a warp
    through the proposed pairs) where that matches better; the warp that matches best kept."""
    from accmocap.mocap.dtw import grid_row

    S = prob.duration_s
    pins = sorted(pins)
    pin_rows = [(grid_row(prob.t, t), s) for t, s in pins]
    best: tuple[float, NDArray, NDArray, int, tuple[float, float]] | None = None
    starts: list[tuple[tuple[float, float], NDArray[np.float64] | None]] = [
        (span, None) for span in spans[: 1 if prob.long else DTW_STARTS + 1]
    ]
    if not pins and not prob.long and spans and any(prob.eases):
        a, b = spans[0]
        starts += [((a, b), eased_stretch(prob, a, b, w)) for w in EASES_S if b - a > 2 * w]
    for k, ((a, b), given) in enumerate(starts):
        initial = _stretch(prob, a, b, pins) if given is None else given
        if k == 0 and through_pairs is not None and prob.cost(through_pairs) < prob.cost(initial):
            initial = through_pairs
        dense, passes = polished_dtw_warp(prob, initial, pin_rows)
        kt, ks = warp_knots(prob.t, dense, S, pins)
        cost = prob.cost(np.interp(prob.t, kt, ks))
        if best is None or cost < best[0]:
            best = (cost, kt, ks, passes, (a, b))
    assert best is not None
    return best[1], best[2], best[3], best[4]


def dtw_from_curves(
    t_s: NDArray[np.float64],
    measured: NDArray[np.float64],
    duration_s: float,
    pins: list[tuple[float, float]],
    resynthesise: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    clip_curves: NDArray[np.float64],
    key_hz: float,
    through_pairs: Callable[[list[tuple[float, float]]], NDArray[np.float64] | None] | None = None,
    on_pace: Callable[[float], None] | None = None,
    eases: tuple[bool, bool] = (False, False),
    rest_beyond_s: float = 0.0,
) -> dict:
    """The whole dtw of `accmocap retime` from curves: t_s (N,) a uniform grid on the take's
    clock; measured (N, P) the take's curves (low-passed; soft-clipped here); resynthesise:
    source times (N,) -> the clip's curves (N, P) (soft-clipped here); clip_curves (M, P) the
    clip's on its own clock (key_hz). ``on_pace`` hears the pace (source s per take s) of the
    best span before the passes (the command line low-passes the clip's points on its own clock
    at it); ``through_pairs`` gives the warp on the grid through pairs proposed on that span
    (or None); ``eases``: whether the clip moves at its first and at its last key
    (retime.moving_ends; those ends may be eased; an eased end comes to rest rest_beyond_s past
    the last key). Returns knots take_t, source_t, passes, the
    spans tried, the end rows and the span the kept warp started from."""
    t = np.asarray(t_s, dtype=np.float64)
    m = np.asarray(measured, dtype=np.float64).reshape(len(t), -1)

    def synthesise(s: NDArray[np.float64]) -> NDArray[np.float64]:
        return soft_clip(np.asarray(resynthesise(s), dtype=np.float64).reshape(m.shape))

    prob = WarpProblem(
        t,
        soft_clip(m),
        synthesise,
        duration_s,
        long=t[-1] - t[0] > LONG_TAKE_S,
        eases=eases,
        rest_beyond_s=rest_beyond_s,
    )
    spans, ends = plan_starts(prob, clip_curves, key_hz, pins)
    a, b = spans[0]
    if on_pace is not None:
        on_pace(duration_s / (b - a))
    prob.ends = ends
    guide = None if through_pairs is None else through_pairs(spans)
    kt, ks, passes, span = best_of_starts(prob, spans, pins, guide)
    return {
        "take_t": kt,
        "source_t": ks,
        "passes": passes,
        "spans": spans,
        "ends": ends,
        "span": span,
    }
