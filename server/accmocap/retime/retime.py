"""Retiming a slow (or keyframed) animation to a take acted at real speed (DESIGN.md section 5).

All comparisons happen on the take's clock: a slowed animation's accelerations shrink with
the square of the slow-down, so the animation's specific force at each sensor's place,
|d²x/dt² − g| / g, is resynthesised under the current warp and compared with the sensors'
|a| (both as |·| − 1, both lightly low-passed). Steps:

1. the span: the uniform stretches that map the animation onto the part of the take it was
   acted in, found by pattern searches on (start, end) from several guesses (the curves' active
   parts), judged on activity envelopes (the plain cost rewards a too-slow stretch);
2. first pairs: peaks of both curves (summed over the sensor pairs) on the take's clock, paired
   automatically (pairs.py), twice (the second time under the first warp, closer);
3. ``dtw``: from the better of the stretch and the smooth warp through those pairs, a coarse
   warp of the activity envelopes, then resynthesise, align by constrained DTW (dtw.py: a band,
   the pins as hard anchors, free ends, all sensor pairs at once), smooth to a monotone warp;
   repeat while it matches better (dtw.settle); then polish by local shifts on the curves and
   keep the pace at the ends; the best of several starts. Once the span is known, the
   animation's points are low-passed on its own clock (at COMPARE_HZ of real time under the
   span's pace) before they are resynthesised: the key-to-key kinks of a slowed clip keyed at
   30 fps otherwise reach the compared band where the take eases in and out; where the take
   is still before or after its motion and the clip moves at that end, the clip may not play
   there (still_ends); one more start is the stretch over the take's motion (on the bench:
   median 8.4 ms, p95 52 ms, from 219 / 508 ms for the uniform stretch; bench/retiming.py);
4. the pairs shown (and ``linear`` / ``smooth``): the peaks paired again under the dtw warp,
   and the paper's piecewise-linear warp or the monotone cubic through them (warp.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from accmocap.errors import UserError
from accmocap.mocap.dtw import grid_row, warp_knots
from accmocap.mocap.dtw_polish import (
    ACTIVE_HZ,
    LONG_TAKE_S,
    WarpProblem,
    polished_dtw_warp,
    soft_clip,
)
from accmocap.mocap.pairs import merge_pins, propose_pairs
from accmocap.mocap.peaks import PeakSettings, find_curve_peaks, point_specific_force_g
from accmocap.mocap.smoothing import frame_rate_hz, lowpass_zero_phase
from accmocap.mocap.warp import evaluate_warp
from accmocap.retime.animation import Animation
from accmocap.retime.take import Take
from accmocap.signal import SIGNAL

COMPARE_HZ = 6.0  # Hz, low-pass of both curves before they are compared (what peaks use too)
ACTIVE_FRACTION = 0.15  # of the envelope's 95th percentile: where a curve is active
PAIR_TOLERANCE_S = (0.3, 0.12)  # the two rounds of pair proposal
PIN_GAP_S = 0.1
STILL_FRACTION = 0.005  # still_ends: of the 95th percentile of |a| - 1: a take still there
END_MARGIN_S = 0.1  # ... and beside its motion, s
PAIRS_KEYED = False
SOURCE_SMOOTH_HZ = COMPARE_HZ  # Hz of real time: the animation's points low-passed on its own clock
DTW_STARTS = 3  # spans tried, the best kept
# Takes longer than LONG_TAKE_S get the quick pipeline (one first guess, one start, the finest
# polish only: dtw_polish): every search step synthesises the whole take, and 10 minutes must
# retime in seconds.


@dataclass
class Retiming:
    method: str
    start_s: float  # take time of the animation's first frame
    end_s: float  # take time of its last frame
    knot_t_s: np.ndarray  # the warp's knots, take clock
    knot_source_s: np.ndarray  # source clock
    pairs: list[tuple[float, float, bool]] = field(default_factory=list)  # (take, source, pinned)
    passes: int = 0  # DTW passes run
    uniform_start_s: float = 0.0
    uniform_end_s: float = 0.0

    def source_at(self, t_s: np.ndarray) -> np.ndarray:
        return evaluate_warp(
            "smooth" if self.method == "smooth" else "linear",
            self.knot_t_s,
            self.knot_source_s,
            t_s,
        )


class _Problem:
    """The take's curves on a uniform grid and the animation to resynthesise on it."""

    def __init__(self, anim: Animation, take: Take, sensors: list[int]):
        self.anim = anim
        self.rate_hz = frame_rate_hz(take.t_s)
        t0, t1 = float(take.t_s[0]), float(take.t_s[-1])
        self.t = t0 + np.arange(int(np.floor((t1 - t0) * self.rate_hz)) + 1) / self.rate_hz
        raw = take.curves(sensors)
        good = (take.flags & 1) == 0 if take.flags.size else np.ones(len(take.t_s), bool)
        good[0] = True
        # a frame's t is its cycle's first edge; sensor s (1..5) is read in slots 3(s-1)..3s-1
        # of 16, so its readings are from later in the cycle (up to 15 ms at 60 Hz)
        slots = SIGNAL.slots_per_cycle
        late_s = [(3 * (s - 1) + 1.5) / slots / self.rate_hz for s in sensors]
        m = np.column_stack(
            [
                np.interp(self.t, take.t_s[good] + late_s[j], raw[good, j])
                for j in range(raw.shape[1])
            ]
        )
        self.long = self.t[-1] - self.t[0] > LONG_TAKE_S
        self.ends: tuple[int | None, int | None] = (None, None)
        self.raw_measured = m
        self.measured = soft_clip(self._smooth(m))

    def _smooth(self, x: np.ndarray) -> np.ndarray:
        return lowpass_zero_phase(x, min(COMPARE_HZ, 0.45 * self.rate_hz), self.rate_hz)

    def synthesise(self, source_t: np.ndarray, keyed: bool = False) -> np.ndarray:
        """The animation's |d²x/dt² − g|/g − 1 (N, P) on the grid, shown at source_t (N,).

        The points are low-passed before they are differentiated, as the simulator does with
        motion capture (marker noise and key-to-key kinks would dominate d²x/dt²): on the
        animation's own clock too once smooth_on_source_clock has run, unless ``keyed`` (the
        peaks that pairs are made of: sharper, as the keys have them)."""
        spline = None if keyed else getattr(self, "_spline", None)
        if spline is None:
            p = self._smooth(self.anim.points_at(source_t))  # (N, P, 3)
        else:
            p = self._smooth(spline(np.clip(source_t, 0.0, self.anim.duration_s)))
        out = np.column_stack(
            [point_specific_force_g(p[:, j], self.rate_hz) - 1.0 for j in range(p.shape[1])]
        )
        return soft_clip(self._smooth(out))

    def smooth_on_source_clock(self, pace: float) -> None:
        """Low-pass the animation's points on its own clock at SOURCE_SMOOTH_HZ of real time,
        given its pace (source s per take s): a body at real speed moves smoothly (the
        simulator smooths motion capture so), while a slowed clip keyed at 30 fps carries
        key-to-key kinks that, where the take eases in or out, the take's clock slows into
        the compared band."""
        if SOURCE_SMOOTH_HZ <= 0 or pace <= 0:
            return
        key_hz = 1.0 / self.anim.bvh.frame_time_s
        cutoff = SOURCE_SMOOTH_HZ / pace
        if cutoff >= 0.45 * key_hz or len(self.anim.key_t_s) < 13:
            return
        pts = lowpass_zero_phase(self.anim.points_m, cutoff, key_hz)
        self._spline = CubicSpline(self.anim.key_t_s, pts, axis=0)
        if hasattr(self, "_env"):
            del self._env

    def warp_problem(self) -> WarpProblem:
        """The pure form for dtw_polish (the clip resynthesised by this problem)."""
        return WarpProblem(
            self.t,
            self.measured,
            self.synthesise,
            self.anim.duration_s,
            self.ends,
            self.long,
            self.rate_hz,
        )

    def uniform(self, start_s: float, end_s: float) -> np.ndarray:
        return (self.t - start_s) * (self.anim.duration_s / (end_s - start_s))

    def cost(self, source_t: np.ndarray) -> float:
        return float(np.mean(np.abs(self.measured - self.synthesise(source_t))))

    def envelope(self, x: np.ndarray) -> np.ndarray:
        return lowpass_zero_phase(np.abs(x), min(ACTIVE_HZ, 0.45 * self.rate_hz), self.rate_hz)

    def span_cost(self, source_t: np.ndarray) -> float:
        """How well the activity envelopes agree: blind to peaks a little apart (a uniform
        stretch cannot place them), not to the level of activity, which goes with the speed
        squared. (The plain cost rewards a too-slow stretch, whose weaker peaks miss less.)"""
        if not hasattr(self, "_env"):
            self._env = self.envelope(self.measured)
        return float(np.mean(np.abs(self._env - self.envelope(self.synthesise(source_t)))))


def _active_span(x: np.ndarray, t: np.ndarray, rate_hz: float) -> tuple[float, float]:
    env = lowpass_zero_phase(np.abs(x), min(ACTIVE_HZ, 0.45 * rate_hz), rate_hz)
    on = np.flatnonzero(env > ACTIVE_FRACTION * np.percentile(env, 95))
    if on.size == 0:
        return float(t[0]), float(t[-1])
    return float(t[on[0]]), float(t[on[-1]])


def find_span(prob: _Problem) -> list[tuple[float, float]]:
    """(start, end) on the take's clock of the uniform stretches that best fit the take, from
    several first guesses, best first."""
    anim = prob.anim
    S = anim.duration_s
    # the animation's own activity, on its own clock (scale-free: |d²x/dt²| of its keys)
    key_hz = 1.0 / anim.bvh.frame_time_s
    acc = np.zeros(len(anim.key_t_s))
    for j in range(anim.points_m.shape[1]):
        acc += point_specific_force_g(anim.points_m[:, j], key_hz) - 1.0
    sa0, sa1 = _active_span(acc, anim.key_t_s, key_hz)
    ta0, ta1 = _active_span(prob.measured.sum(axis=1), prob.t, prob.rate_hz)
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
        return [(max(a, first), min(b, last)) for a, b in guesses if b - a >= 0.2] or [
            (first, last)
        ]
    found = sorted(_pattern_search(prob, a, b) for a, b in guesses if b - a >= 0.2)
    if not found:
        return [(first, last)]
    spans: list[tuple[float, float]] = []
    for _, a, b in found:  # several starts, best first: the cost has local minima
        if all(abs(a - a2) + abs(b - b2) > 0.1 for a2, b2 in spans):
            spans.append((max(a, first), min(b, last)))
    return spans


def _pattern_search(prob: _Problem, start: float, end: float) -> tuple[float, float, float]:
    """(cost, start, end) of the best uniform stretch near (start, end), steps halving."""
    best = prob.span_cost(prob.uniform(start, end))
    step = max(0.1 * (end - start), 0.05)
    while step > (0.02 if prob.long else 0.004):
        moved = False
        for ds, de in ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, 1), (-1, 1), (1, -1)):
            s2, e2 = start + ds * step, end + de * step
            if e2 - s2 < 0.2:
                continue
            c = prob.span_cost(prob.uniform(s2, e2))
            if c < best:
                best, start, end, moved = c, s2, e2, True
                break
        if not moved:
            step /= 2
    return best, start, end


def _combined_peaks(x: np.ndarray, t: np.ndarray, rate_hz: float):
    return find_curve_peaks(x.sum(axis=1), rate_hz, t, PeakSettings(smooth_hz=0.0))


def check_peaks(prob: _Problem, start: float, end: float, take_name: str, anim_name: str) -> None:
    """UserError when either side has no peaks to retime from (issue 14 item 6); the
    animation's are looked for on the take's clock, under the uniform stretch."""
    if _combined_peaks(prob.measured, prob.t, prob.rate_hz).index.size == 0:
        raise UserError(
            f"no acceleration peaks in {take_name} at the paired sensors: the take hardly moves "
            "there; is it the take acted for this animation, and are the pairs right?"
        )
    synth = prob.synthesise(prob.uniform(start, end))
    if _combined_peaks(synth, prob.t, prob.rate_hz).index.size == 0:
        raise UserError(
            f"no acceleration peaks in {anim_name} at the paired joints: the animation hardly "
            "moves there; pair joints that move"
        )


def _knots(
    start: float, end: float, S: float, pairs: list[tuple[float, float, bool]]
) -> tuple[np.ndarray, np.ndarray]:
    kt = [start] + [p[0] for p in pairs] + [end]
    ks = [0.0] + [p[1] for p in pairs] + [S]
    return np.array(kt), np.array(ks)


def auto_pairs(
    prob: _Problem,
    start: float,
    end: float,
    pins: list[tuple[float, float]],
    placed_by: np.ndarray | None = None,
) -> list[tuple[float, float, bool]]:
    """Pairs of peaks: the animation's placed on the take's clock by the uniform stretch, then
    by the warp through the first pairs; or, given a dense warp (``placed_by``), by it, once,
    with the closer tolerance."""
    S = prob.anim.duration_s
    take_pk = _combined_peaks(prob.measured, prob.t, prob.rate_hz)
    inside = (take_pk.t_s > start) & (take_pk.t_s < end)
    pairs: list[tuple[float, float, bool]] = [(t, s, True) for t, s in pins]
    rounds = PAIR_TOLERANCE_S if placed_by is None else PAIR_TOLERANCE_S[-1:]
    for tol in rounds:
        kt, ks = _knots(start, end, S, pairs)
        src = evaluate_warp("linear", kt, ks, prob.t) if placed_by is None else placed_by
        anim_pk = _combined_peaks(prob.synthesise(src, keyed=True), prob.t, prob.rate_hz)
        a_in = (anim_pk.t_s > start) & (anim_pk.t_s < end)
        idx = propose_pairs(
            take_pk.t_s[inside],
            take_pk.prominence[inside],
            anim_pk.t_s[a_in],
            anim_pk.prominence[a_in],
            tol,
        )
        a_src = np.interp(anim_pk.t_s[a_in], prob.t, src)
        proposed = [(float(take_pk.t_s[inside][i]), float(a_src[j])) for i, j in idx]
        pairs = merge_pins(proposed, pins, PIN_GAP_S)
    return pairs


def _row(prob: _Problem, t_s: float) -> int:
    return int(np.clip(round((t_s - prob.t[0]) * prob.rate_hz), 0, len(prob.t) - 1))


def retime(
    anim: Animation,
    take: Take,
    sensors: list[int],
    method: str = "dtw",
    pins: list[tuple[float, float]] | None = None,
    take_name: str = "the take",
) -> Retiming:
    pins = sorted(pins or [])
    prob = _Problem(anim, take, sensors)
    spans = find_span(prob)
    if pins:  # every span holds the pins (a pin past a span's end made its knots cross)
        first, last = pins[0][0] - PIN_GAP_S, pins[-1][0] + PIN_GAP_S
        spans = [(min(a, first), max(b, last)) for a, b in spans]
    start, end = spans[0]
    prob.smooth_on_source_clock(anim.duration_s / (end - start))
    lo, hi = still_ends(prob)
    if pins:  # a user's pin overrides: the clip plays where a pin says it does
        rows = [grid_row(prob.t, t) for t, _ in pins]
        lo = None if lo is None else min(lo, min(rows) - 1)
        hi = None if hi is None else max(hi, max(rows) + 1)
    prob.ends = (lo, hi)
    moves = moving_rows(prob)
    if moves is not None and not prob.long:  # one more start: the take's motion
        a, b = float(prob.t[moves[0]]), float(prob.t[moves[1]])
        if b - a >= 0.2 and all(abs(a - a2) + abs(b - b2) > 0.1 for a2, b2 in spans):
            spans = [*spans[:DTW_STARTS], (a, b)]
    check_peaks(prob, start, end, take_name, anim.path.name)
    S = anim.duration_s
    if method not in ("linear", "smooth", "dtw"):
        raise UserError(f"unknown --method {method!r}: use dtw, smooth or linear")
    pairs = auto_pairs(prob, start, end, pins)
    kt, ks = _knots(start, end, S, pairs)
    # start from the better of the uniform stretch and the smooth warp through the proposed
    # pairs (wrong pairs make the latter worse); from each of the spans found; keep the best
    best: tuple[float, Retiming] | None = None
    pin_rows = [(grid_row(prob.t, t), s) for t, s in pins]
    for k, (a, b) in enumerate(spans[: 1 if prob.long else DTW_STARTS + 1]):
        # the stretch over the span (through the pins, if any: they are hard)
        pa, pb = _knots(a, b, S, [(t, s_, True) for t, s_ in pins if a < t < b])
        initial = evaluate_warp("smooth" if pins else "linear", pa, pb, prob.t)
        if k == 0:
            through_pairs = evaluate_warp("smooth", kt, ks, prob.t)
            if prob.cost(through_pairs) < prob.cost(initial):
                initial = through_pairs
        dense, passes = polished_dtw_warp(prob.warp_problem(), initial, pin_rows)
        kt_d, ks_d = warp_knots(prob.t, dense, S, pins)
        result = Retiming("dtw", float(kt_d[0]), float(kt_d[-1]), kt_d, ks_d, pairs, passes, a, b)
        cost = prob.cost(result.source_at(prob.t))
        if best is None or cost < best[0]:
            best = (cost, result)
    assert best is not None
    dtw = best[1]
    # the pairs a user sees (and linear / smooth go through): peaks paired under the dtw warp
    dtw.pairs = auto_pairs(prob, dtw.start_s, dtw.end_s, pins, dtw.source_at(prob.t))
    if method == "dtw":
        return dtw
    kt, ks = _knots(dtw.start_s, dtw.end_s, S, dtw.pairs)
    return Retiming(method, dtw.start_s, dtw.end_s, kt, ks, dtw.pairs, 0, start, end)


def moving_rows(prob: _Problem) -> tuple[int, int] | None:
    """The first and last row where the take moves: |a| - 1 (summed over the pairs) above
    STILL_FRACTION of its 95th percentile."""
    x = np.abs(prob.measured.sum(axis=1))
    on = np.flatnonzero(x > STILL_FRACTION * np.percentile(x, 95))
    return (int(on[0]), int(on[-1])) if on.size else None


def still_ends(prob: _Problem) -> tuple[int | None, int | None]:
    """The earliest row the warp may leave the clip's first frame and the latest it may reach
    its last: where the take is still before (after) its motion and the clip moves at its start
    (end), the clip cannot play there; a match there is arbitrary (still against a clip crawling
    through its end, whose accelerations fade with the speed squared, costs little), and DTW
    let the walk's last second crawl on a second past the take's end. Still: below
    STILL_FRACTION of the 95th percentile of |a| - 1 (summed over the pairs), END_MARGIN_S
    beside it. None where a side has no such stillness."""
    n = len(prob.t)
    moves = moving_rows(prob)
    if moves is None:
        return None, None
    anim = prob.anim
    key_hz = 1.0 / anim.bvh.frame_time_s
    acc = np.zeros(len(anim.key_t_s))
    for j in range(anim.points_m.shape[1]):
        acc += np.abs(point_specific_force_g(anim.points_m[:, j], key_hz) - 1.0)
    edge = max(1, round(END_MARGIN_S * key_hz))
    moving = STILL_FRACTION * np.percentile(acc, 95)
    margin = round(END_MARGIN_S * prob.rate_hz)
    lo = moves[0] - margin
    hi = moves[1] + margin
    start = lo if lo > 0 and acc[:edge].max() > moving else None
    end = hi if hi < n - 1 and acc[-edge:].max() > moving else None
    return start, end
