"""The whole ``dtw`` warp of `accmocap retime` from curves on one clock (DESIGN.md section 5).

dtw.py aligns and settles; this adds what the command line does around it, as pure maths over
arrays and a resynthesis callback, so the page (web/src/mocap/dtwPolish.ts) gets the same warp
from the same curves:

1. ``soft_clip``: both curves softly clipped above SATURATION_KNEE_G (a sensor saturates where
   an animation's hand does not);
2. a coarse warp of the activity envelopes (``refine_shifts_at`` on envelopes, COARSE_LEVELS):
   the ease in and out, the drift;
3. DTW passes until the warp settles (dtw.settle, the ends free within ``ends``);
4. the polish: local shifts on the resynthesised curves themselves (REFINE_LEVELS), the warp
   kept within ``ends``;
5. bridges over stalls (``bridge_stall``): where the polish ran ahead and then stalled (a
   local minimum where the sensors saturate), a straight stretch at the neighbours' pace
   replaces up to a second of the warp when that matches clearly better (BRIDGE_GAIN), and the
   shifts polish it again there only (``refine_shifts_at``'s window); repeated
   (BRIDGE_ROUNDS);
6. the pace kept at the ends (``keep_pace_at_ends``), then each end eased from (to) rest where
   that matches better (``ease_ends``).

Steps 2, 4, 5 and 6 only without pins (they would move them). A ``long`` take (more than 90 s)
gets the quick form: two DTW passes, the finest polish level only, no bridges, no eases.

TypeScript twin: web/src/mocap/dtwPolish.ts (shared/vectors/mocap.dtw_polish).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from accmocap.mocap.dtw import MAX_PASSES, grid_row, settle, warp_ends, warp_knots
from accmocap.mocap.smoothing import lowpass_zero_phase

SATURATION_KNEE_G = 1.0  # |a| - 1 above which both curves are softly clipped, g
SATURATION_SPAN_G = 0.5  # ... to at most KNEE + SPAN, g
ACTIVE_HZ = 1.0  # Hz, envelope of a curve's activity
PACE_EDGES_S = (0.3,)  # keep_pace_at_ends: the edges it may straighten, s (longer ones: worse)
PACE_WINDOW_S = 0.5  # the pace next to them, s
PACE_TOLERANCE = 0.05  # the most the straight edges may cost more, fraction
EASE_REACH_S = 1.5  # ease_ends: the joins tried lie this close to the warp's end, s
EASE_STEP_S = 0.05  # ... this far apart, s
END_JOIN_S = 1.2  # keep_within_ends: the part of the warp next to an end compressed, s
SLOW_PENALTY = 0.3  # per row and unit of log speed below the mean, of the mean |measured|
MAX_SPEED = 2.5  # the polish keeps the warp under this many times its mean speed
LONG_PASSES = 2  # DTW passes of a long take
LONG_TAKE_S = 90.0  # s: takes longer than this get the quick form
# the polish on the activity envelopes, before DTW: (s between knots, shifts tried in s)
COARSE_LEVELS = ((1.0, (0.256, 0.128, 0.064)), (0.5, (0.064, 0.032)))
# refine_shifts: (s between knots, the shifts tried in s), coarse to fine
REFINE_LEVELS = (
    (0.8, (0.256, 0.128)),
    (0.4, (0.128, 0.064, 0.032)),
    (0.2, (0.032, 0.016, 0.008)),
    (0.1, (0.008, 0.004)),
)
QUICK_REFINE_LEVELS = ((0.2, (0.008,)),)
REFINE_ROUNDS = 3
# bridge_stall: the lengths of warp a straight stretch may replace (s), where they may start
# (every BRIDGE_STEP_S, none within BRIDGE_EDGE_S of the warp's ends, where keep_pace_at_ends
# decides), which are tried (the stretch's frames match at least BRIDGE_HOT times worse than
# the take's on average, and the line moves a frame by at least BRIDGE_MOVE_S on the take's
# clock: a stall is both; this skips 9 in 10 tries, a 1-minute take's whole command 2.3 -> 2.7 s
# instead of 3.5 -> 12 s), the least relative gain in cost that keeps one, the polish's reach
# past it (s), and the rounds. On the bench (seeds 1-4) pirouette 2x s4's p95 went from 171 to
# 54 ms (held out, 2x s6: 114 -> 58 ms), the other cases as before; a smaller gain (0.3-1 %)
# let bridges trade the ends' frames for noise elsewhere.
BRIDGE_WIDTHS_S = (0.4, 0.6, 0.8, 1.0)
BRIDGE_STEP_S = 0.1
BRIDGE_EDGE_S = 0.5
BRIDGE_HOT = 1.2
BRIDGE_MOVE_S = 0.1
BRIDGE_GAIN = 0.03
BRIDGE_REACH_S = 0.4
BRIDGE_ROUNDS = 3


def soft_clip(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Soft clip above SATURATION_KNEE_G towards KNEE + SPAN: a sensor clips near 2.5 g per
    axis (3.3 V supply, 0.66 V/g), where an animation's hand may reach 13 g (the pirouette);
    compared unclipped, those frames outweighed the rest and the true warp cost more than a
    wrong one."""
    k, w = SATURATION_KNEE_G, SATURATION_SPAN_G
    return np.where(x > k, k + w * np.tanh((x - k) / w), x)


@dataclass
class WarpProblem:
    """The take's curves on a uniform grid and how to resynthesise the clip's on it."""

    t: NDArray[np.float64]  # s, the uniform grid on the take's clock (N,)
    measured: NDArray[np.float64]  # the take's curves (N, P), low-passed and soft-clipped
    synthesise: Callable[[NDArray[np.float64]], NDArray[np.float64]]  # source t (N,) -> (N, P)
    duration_s: float  # the clip's length, s
    ends: tuple[int | None, int | None] = (None, None)  # rows: earliest start, latest end
    long: bool = False  # the quick pipeline
    rate_hz: float = 0.0  # Hz, the grid's rate (0: 1 / its median step)
    eases: tuple[bool, bool] = (False, False)  # the clip moves at its start, its end: ease_ends
    rest_beyond_s: float = 0.0  # ease_ends: the motion comes to rest this far past the last key

    def __post_init__(self) -> None:
        if self.rate_hz <= 0:
            self.rate_hz = 1.0 / float(np.median(np.diff(self.t)))

    def cost(self, source_t: NDArray[np.float64]) -> float:
        return float(np.mean(np.abs(self.measured - self.synthesise(source_t))))

    def envelope(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        rate = self.rate_hz
        return lowpass_zero_phase(np.abs(x), min(ACTIVE_HZ, 0.45 * rate), rate)


def polished_dtw_warp(
    prob: WarpProblem, initial: NDArray[np.float64], pins: list[tuple[int, float]]
) -> tuple[NDArray[np.float64], int]:
    """The dense dtw warp (source time per row) from ``initial`` and the DTW passes run: a
    coarse warp of the activity, DTW passes until it settles, then the polish; the polishes
    only without pins (rows, source times), which would move them."""
    if not pins and not prob.long:
        for knot_s, steps in COARSE_LEVELS:
            initial = refine_shifts_at(prob, initial, knot_s, steps, envelope=True)
    dense, passes = settle(
        prob.t,
        prob.measured,
        prob.synthesise(initial),
        initial,
        prob.duration_s,
        pins,
        prob.synthesise,
        max_passes=LONG_PASSES if prob.long else MAX_PASSES,
        ends=prob.ends,
    )
    if not pins:
        dense = keep_within_ends(prob, refine_shifts(prob, dense))
        for _ in range(0 if prob.long else BRIDGE_ROUNDS):
            bridged = bridge_stall(prob, dense)
            if bridged is None:
                break
            dense, (a_s, b_s) = bridged
            window = (a_s - BRIDGE_REACH_S, b_s + BRIDGE_REACH_S)
            for knot_s, steps in REFINE_LEVELS:
                dense = refine_shifts_at(prob, dense, knot_s, steps, window=window)
        dense = keep_pace_at_ends(prob, dense)
        if not prob.long:  # each try synthesises the whole take
            dense = ease_ends(prob, dense)
        dense = keep_within_ends(prob, dense)
    return dense, passes


def bridge_stall(
    prob: WarpProblem, src: NDArray[np.float64]
) -> tuple[NDArray[np.float64], tuple[float, float]] | None:
    """The warp with the straight stretch that matches best in place of its own between two
    rows (BRIDGE_WIDTHS_S apart, starting every BRIDGE_STEP_S, BRIDGE_EDGE_S clear of where
    it leaves 0 and reaches duration_s; tried where the frames between match BRIDGE_HOT times
    worse than the take's mean and the line moves one by BRIDGE_MOVE_S), and that stretch's
    ends (s); None unless it costs at least BRIDGE_GAIN less than src. Where the sensors
    saturate the passes can run ahead and then stall (each local shift back costs more before
    it costs less); the line follows the pace of the warp on either side across it."""
    t = prob.t
    r0, r1 = warp_ends(src, prob.duration_s)
    edge = round(BRIDGE_EDGE_S * prob.rate_hz)
    step = max(1, round(BRIDGE_STEP_S * prob.rate_hz))
    rows = np.abs(prob.measured - prob.synthesise(src)).sum(axis=1)
    upto = np.concatenate([[0.0], np.cumsum(rows)])  # the rows' cost summed before each row
    hot = BRIDGE_HOT * upto[-1] / len(rows)
    base = prob.cost(src)
    best_cost = (1.0 - BRIDGE_GAIN) * base
    best: tuple[NDArray[np.float64], tuple[float, float]] | None = None
    for width_s in BRIDGE_WIDTHS_S:
        width = round(width_s * prob.rate_hz)
        for a in range(r0 + edge, r1 - edge - width + 1, step):
            b = a + width
            rise = src[b] - src[a]
            if not rise > 0 or (upto[b + 1] - upto[a]) / (width + 1) < hot:
                continue
            line = src[a] + rise * (t[a : b + 1] - t[a]) / (t[b] - t[a])
            if float(np.max(np.abs(line - src[a : b + 1]))) < BRIDGE_MOVE_S * rise / (t[b] - t[a]):
                continue
            trial = src.copy()
            trial[a : b + 1] = line
            cost = prob.cost(trial)
            if cost < best_cost:
                best_cost, best = cost, (trial, (float(t[a]), float(t[b])))
    return best


def refine_shifts(prob: WarpProblem, src: NDArray[np.float64]) -> NDArray[np.float64]:
    """refine_shifts_at on every level of REFINE_LEVELS, coarse to fine."""
    for knot_s, steps in QUICK_REFINE_LEVELS if prob.long else REFINE_LEVELS:
        src = refine_shifts_at(prob, src, knot_s, steps)
    return src


def refine_shifts_at(
    prob: WarpProblem,
    src: NDArray[np.float64],
    knot_s: float,
    steps: tuple[float, ...],
    envelope: bool = False,
    window: tuple[float, float] | None = None,
) -> NDArray[np.float64]:
    """Polish a dense warp on the resynthesised curves themselves: the frames around each knot
    (every knot_s) are shifted on the take's clock by +-delta (a hat-shaped shift, so the
    warp stays increasing), every other knot at once, kept where the knot's own frames then
    match better; delta runs through steps; with ``window`` (s), only the knots inside it
    move. DTW's matches are frame-steps
    (1/60 s) and blind to the speed-squared change of amplitude that a shift brings; this sees
    both."""
    t = prob.t
    S = prob.duration_s
    h = knot_s
    knots = np.arange(t[0] - h, t[-1] + 2 * h, h)
    shift = np.zeros(len(knots))

    def warp_of(sh: NDArray[np.float64]) -> NDArray[np.float64]:
        disp = np.interp(t, knots, sh)
        return np.interp(t - disp, t, src)

    env_m = prob.envelope(prob.measured) if envelope else None

    owner = np.clip(np.round((t - knots[0]) / h).astype(int), 0, len(knots) - 1)
    moving = (src > 0) & (src < S)
    span_s = max(float(np.count_nonzero(moving)) / prob.rate_hz, 1e-3)
    mean_speed = S / span_s
    top_speed = MAX_SPEED * mean_speed
    weight = SLOW_PENALTY * float(np.mean(np.abs(prob.measured)))

    def row_cost(w: NDArray[np.float64]) -> NDArray[np.float64]:
        if env_m is not None:
            c = np.abs(env_m - prob.envelope(prob.synthesise(w))).sum(axis=1)
        else:
            c = np.abs(prob.measured - prob.synthesise(w)).sum(axis=1)
        # crawling through the animation makes its accelerations vanish (speed squared), which
        # matches a still take cheaply: a warp pays for running far below its mean speed
        inside = (w > 0) & (w < S)
        speed = np.maximum(np.gradient(w, t), 1e-3 * mean_speed)
        return c + np.where(inside, weight * np.maximum(0.0, -np.log(speed / mean_speed)), 0.0)

    cur = row_cost(warp_of(shift))
    for delta in steps:
        for _ in range(REFINE_ROUNDS):
            changed = 0
            for parity in (0, 1):
                mask = (np.arange(len(knots)) % 2) == parity
                if window is not None:
                    mask &= (knots >= window[0]) & (knots <= window[1])
                base = np.bincount(owner, cur, len(knots))
                best = base.copy()
                best_d = np.zeros(len(knots))
                for d in (-delta, delta):
                    trial = shift + np.where(mask, d, 0.0)
                    w = warp_of(trial)
                    c = row_cost(w)
                    k_cost = np.bincount(owner, c, len(knots))
                    fast = np.zeros(len(knots))  # the warp's top speed on each knot's frames
                    np.maximum.at(fast, owner, np.gradient(w, t))
                    better = mask & (k_cost < best - 1e-12) & (fast <= top_speed)
                    best = np.where(better, k_cost, best)
                    best_d = np.where(better, d, best_d)
                # a knot may not shift more than half a knot spacing past its neighbours
                # (they hold still in this step), so the warp never runs backwards
                trial = shift + best_d
                gap = np.maximum(
                    np.abs(trial - np.concatenate([[trial[0]], shift[:-1]])),
                    np.abs(trial - np.concatenate([shift[1:], [trial[-1]]])),
                )
                best_d = np.where(gap <= 0.5 * h, best_d, 0.0)
                if np.any(best_d != 0):
                    c = row_cost(warp_of(shift + best_d))
                    if c.sum() < cur.sum():  # the knots' own frames judge; the whole take keeps it
                        shift = shift + best_d
                        changed += int(np.count_nonzero(best_d))
                        cur = c
            if changed == 0:
                break
    return warp_of(shift)


def keep_within_ends(prob: WarpProblem, src: NDArray[np.float64]) -> NDArray[np.float64]:
    """The warp with its start (end) moved to prob.ends where it lies beyond, the END_JOIN_S
    next to it compressed to fit."""
    S = prob.duration_s
    t = prob.t
    lo, hi = prob.ends
    out = src
    r0, r1 = warp_ends(out, S)
    if hi is not None and r1 > hi:
        b, new_b = float(t[r1]), float(t[hi])
        p = max(float(t[r0]), new_b - END_JOIN_S)
        if new_b - p > 0.1:
            old = np.where(t > p, p + (t - p) * (b - p) / (new_b - p), t)
            out = np.interp(old, t, out)
    r0, r1 = warp_ends(out, S)
    if lo is not None and r0 < lo:
        a, new_a = float(t[r0]), float(t[lo])
        p = min(float(t[r1]), new_a + END_JOIN_S)
        if p - new_a > 0.1:
            old = np.where(t < p, p - (p - t) * (p - a) / (p - new_a), t)
            out = np.interp(old, t, out)
    return out


def keep_pace_at_ends(prob: WarpProblem, src: NDArray[np.float64]) -> NDArray[np.float64]:
    """The first and last stretch of the warp (each length in PACE_EDGES_S tried) follow the pace
    of the PACE_WINDOW_S next to them, in a straight line, when that costs at most
    PACE_TOLERANCE more (the cheapest such is kept): where the animation starts and ends the
    curves say little (an actor eases in and out), and a warp left alone there tends to rush to
    its end, where an animator expects the pace kept. Measured on the bench's walk at 2.5x: p95
    from 315 to 91 ms."""
    S = prob.duration_s
    t = prob.t
    n = len(t)
    window = max(2, round(PACE_WINDOW_S * prob.rate_hz))
    out = src.copy()
    for at_end in (True, False):
        base = prob.cost(out)
        best: tuple[float, NDArray[np.float64] | None] = (base * (1 + PACE_TOLERANCE), None)
        r0 = max(int(np.searchsorted(out, 0.0, "right")) - 1, 0)
        r1 = min(int(np.searchsorted(out, S - 1e-9, "left")), n - 1)
        for edge_s in PACE_EDGES_S:
            edge = max(2, round(edge_s * prob.rate_hz))
            if r1 - r0 < 2 * (edge + window):
                continue
            trial = out.copy()
            if at_end:  # from row p = r1 - edge on, at the pace of the window before p
                p = r1 - edge
                v = (out[p] - out[p - window]) / (t[p] - t[p - window])
                if v <= 0:
                    continue
                trial[p:] = np.minimum(out[p] + v * (t[p:] - t[p]), S)
            else:  # up to row p = r0 + edge, at the pace of the window after p
                p = r0 + edge
                v = (out[p + window] - out[p]) / (t[p + window] - t[p])
                if v <= 0:
                    continue
                trial[: p + 1] = np.maximum(out[p] - v * (t[p] - t[: p + 1]), 0.0)
            c = prob.cost(trial)
            if c <= best[0]:
                best = (c, trial)
        if best[1] is not None:
            out = best[1]
    return out


def eased_integral(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The integral of a speed that rises from 0 to 1 over x in [0, 1] as the quintic smoothstep
    10x^3 - 15x^4 + 6x^5 (a minimum-jerk ramp: no jump in speed nor in acceleration at either
    end): 0 below 0, x^6 - 3x^5 + 2.5x^4 on [0, 1], x - 1/2 above."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, None)
    return np.where(x < 1.0, x**4 * (2.5 + x * (x - 3.0)), x - 0.5)


def ease_ends(prob: WarpProblem, src: NDArray[np.float64]) -> NDArray[np.float64]:
    """The warp with each end eased from (to) rest where that matches better. A performer starts
    and stops at rest, so where the clip moves at its first (last) frame the warp's speed must
    rise from 0 (fall to 0) there; the curves hardly show it (the accelerations fade with the
    speed squared) and neither the passes nor the polish find it. For each join row j every
    EASE_STEP_S within EASE_REACH_S of the warp's end, the ease (eased_integral) that meets the
    warp at j with its value s_j and its pace v_j (over PACE_WINDOW_S beyond j) replaces the warp
    up to j: it leaves 0 at t_j - 2 s_j / v_j. One that would begin before the take (before the
    ends' row) begins there instead, faster; at the start the ease from the earliest row (the
    take's first, or where it starts moving) to j is tried too. The cheapest is kept where it costs less than the
    warp; the start first, then the end; only at the ends where the clip moves (``prob.eases``:
    a clip that starts or ends at rest needs no ease)."""
    S = prob.duration_s
    t = prob.t
    n = len(t)
    window = max(2, round(PACE_WINDOW_S * prob.rate_hz))
    step = max(1, round(EASE_STEP_S * prob.rate_hz))
    reach = round(EASE_REACH_S * prob.rate_hz)
    lo = 0 if prob.ends[0] is None else prob.ends[0]
    hi = n - 1 if prob.ends[1] is None else prob.ends[1]
    out = src.copy()
    for at_end in (False, True):
        if not prob.eases[at_end]:
            continue
        r0, r1 = warp_ends(out, S)
        best_cost, best = prob.cost(out), None
        for k in range(step, reach + 1, step):
            j = r1 - k if at_end else r0 + k
            if not r0 + 1 < j < r1 - 1 or j < window or j + window > n - 1:
                continue
            if at_end:
                v = (out[j] - out[j - window]) / (t[j] - t[j - window])
                left = S + prob.rest_beyond_s - out[j]
                w = min(2.0 * left / v, t[hi] - t[j]) if v > 0 else 0.0
            else:
                v = (out[j + window] - out[j]) / (t[j + window] - t[j])
                left = out[j]
                w = min(2.0 * left / v, t[j] - t[lo]) if v > 0 else 0.0
            if not (left > 0 and w > 0):
                continue
            # at the start, also the ease from the earliest row (where the take starts moving)
            widths = [w] if at_end or t[j] - t[lo] <= w else [w, t[j] - t[lo]]
            for w in widths:
                trial = out.copy()
                if at_end:
                    rest = S + prob.rest_beyond_s
                    trial[j:] = np.minimum(
                        rest - 2.0 * left * eased_integral((t[j] + w - t[j:]) / w), S
                    )
                else:
                    trial[: j + 1] = 2.0 * left * eased_integral((t[: j + 1] - (t[j] - w)) / w)
                c = prob.cost(trial)
                if c < best_cost:
                    best_cost, best = c, trial
        if best is not None:
            out = best
    return out


def polished_warp_from_curves(
    t_s: NDArray[np.float64],
    measured: NDArray[np.float64],
    source_t: NDArray[np.float64],
    duration_s: float,
    pins: list[tuple[float, float]],
    resynthesise: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    earliest_start_s: float | None = None,
    latest_end_s: float | None = None,
    eases: tuple[bool, bool] = (False, False),
    rest_beyond_s: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """The dtw warp's knots (take_t, source_t) and the DTW passes run, as `accmocap retime`
    makes it from one start: t_s (N,) a uniform grid on the take's clock; measured (N, P) the
    take's curves there (low-passed; soft-clipped here); source_t (N,) the warp to start from;
    pins (take time, source time); resynthesise: source times (N,) -> the clip's curves (N, P)
    (soft-clipped here); the clip may not leave its first frame before earliest_start_s nor
    reach its last after latest_end_s (where the take is still); ``eases``: whether the clip
    moves at its start, at its end (ease_ends), and an eased end comes to rest rest_beyond_s
    (of the clip) past its last key."""
    t = np.asarray(t_s, dtype=np.float64)
    m = np.asarray(measured, dtype=np.float64)
    if m.ndim == 1:
        m = m[:, None]

    def synthesise(s: NDArray[np.float64]) -> NDArray[np.float64]:
        return soft_clip(np.asarray(resynthesise(s), dtype=np.float64).reshape(m.shape))

    ends = (
        None if earliest_start_s is None else grid_row(t, earliest_start_s),
        None if latest_end_s is None else grid_row(t, latest_end_s),
    )
    prob = WarpProblem(
        t,
        soft_clip(m),
        synthesise,
        duration_s,
        ends,
        t[-1] - t[0] > LONG_TAKE_S,
        eases=eases,
        rest_beyond_s=rest_beyond_s,
    )
    sorted_pins = sorted(pins)
    pin_rows = [(grid_row(t, pt), ps) for pt, ps in sorted_pins]
    dense, passes = polished_dtw_warp(prob, np.asarray(source_t, dtype=np.float64), pin_rows)
    kt, ks = warp_knots(t, dense, duration_s, sorted_pins)
    return kt, ks, passes
