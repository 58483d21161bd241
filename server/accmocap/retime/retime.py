"""Retiming a slow (or keyframed) animation to a take acted at real speed (DESIGN.md section 5).

All comparisons happen on the take's clock: a slowed animation's accelerations shrink with
the square of the slow-down, so the animation's specific force at each sensor's place,
|d²x/dt² − g| / g, is resynthesised under the current warp and compared with the sensors'
|a| (both as |·| − 1, both lightly low-passed). Beside it, per pair, a second channel that
needs no mounting calibration either: how fast the specific force turns (peaks.turn_curve,
|f × f'| / |f| of the force low-passed at TURN_HZ), in the sensor's own frame for the take
and in the bone's frame for the animation (a fixed mounting rotation leaves it unchanged).
While a limb tilts slowly (a performer easing in or out, where |a| − 1 is flat) gravity
turns in the limb's frame, and this channel has timing where |a| − 1 has none. Steps:

1. the span: the uniform stretches that map the animation onto the part of the take it was
   acted in, found by pattern searches on (start, end) from several guesses (the curves' active
   parts), judged on activity envelopes (the plain cost rewards a too-slow stretch)
   (mocap/dtw_span.py plan_starts);
2. first pairs: peaks of both curves (summed over the sensor pairs) on the take's clock, paired
   automatically (pairs.py), twice (the second time under the first warp, closer);
3. ``dtw``: from the better of the stretch and the smooth warp through those pairs, a coarse
   warp of the activity envelopes, then resynthesise, align by constrained DTW (dtw.py: a band,
   the pins as hard anchors, free ends, all sensor pairs at once), smooth to a monotone warp;
   repeat while it matches better (dtw.settle); then polish by local shifts on the curves and
   keep the pace at the ends (mocap/dtw_polish.py); the best of several starts
   (dtw_span.best_of_starts). The maths of steps 1 and 3 is pure, over arrays and a
   resynthesis callback, twinned in web/src/mocap (the page's dtw). Once the span is known, the
   animation's points are low-passed on its own clock (at SOURCE_SMOOTH_HZ of real time under
   the span's pace) before they are resynthesised: the key-to-key kinks of a slowed clip keyed
   at 30 fps otherwise reach the compared band where the take eases in and out; where the take
   is still before or after its motion and the clip moves at that end, the clip may not play
   there (still_ends); one more start is the stretch over the take's motion; a straight
   bridge over a stall where the passes ran ahead (dtw_polish.bridge_stall); where the clip
   moves at its first (last) key (moving_ends), a performer starting (stopping) at rest eases
   in (out): one more start is the stretch with eased ends, and each end is eased where that
   matches better (dtw_polish.ease_ends). The points' low-pass on the clip's own clock keeps
   their velocity at the clip's ends (lowpass_keeping_ends: a filter starting and ending at
   rest stopped the clip there, and under the true warp the take's ease out matched the
   resynthesis twice as badly). Figures: bench/retiming.py, README.md;
4. the pairs shown (and ``linear`` / ``smooth``): the peaks paired again under the dtw warp,
   and the paper's piecewise-linear warp or the monotone cubic through them (warp.py); from
   each end of the span to its nearest pair, where no pair says how the take got there, the
   dtw warp's shape scaled to meet the pair (warp.through_ends: a straight line there was the
   uniform stretch's mistake through the performer's ease in and out, and held most of the
   frames of linear's p95, bench/retiming_pairs.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from accmocap.errors import UserError
from accmocap.mocap.dtw_polish import (
    ACTIVE_HZ,
    LONG_TAKE_S,
    WarpProblem,
    soft_clip,
)
from accmocap.mocap.dtw_span import best_of_starts, plan_starts
from accmocap.mocap.pairs import merge_pins, propose_pairs
from accmocap.mocap.peaks import (
    PeakSettings,
    bone_specific_force_g,
    find_curve_peaks,
    point_specific_force_g,
    turn_curve,
)
from accmocap.mocap.smoothing import frame_rate_hz, lowpass_zero_phase
from accmocap.mocap.warp import evaluate_warp, through_ends
from accmocap.retime.animation import Animation
from accmocap.retime.take import Take
from accmocap.signal import SIGNAL

COMPARE_HZ = 6.0  # Hz, low-pass of both curves before they are compared (what peaks use too)
PAIR_TOLERANCE_S = (0.3, 0.12)  # the two rounds of pair proposal
# the one round under a dense warp (the dtw warp: the pairs shown, and linear / smooth): a pair
# only where the two peaks agree under it within this (2.4 grid steps at 60 Hz). On the bench
# (seeds 1-4) the take peak lands on dtw's time of its partner's source within one grid step
# in most pairs; the few 50-100 ms apart were wrong by as much against the truth (walk 3x s2:
# +97 ms, +114 ms from the truth) and pulled linear through them (bench/retiming_pairs.py)
PAIR_AGREE_S = 0.04
PIN_GAP_S = 0.1
PAIRS_KEYED = False
# Hz of real time: the animation's points low-passed on its own clock (under the span's pace)
# once the span is known, so the key-to-key kinks of a clip keyed at 30 fps do not reach the
# compared band where the take eases in and out. Was COMPARE_HZ (6 Hz), which also smeared what
# a real body does quickly: the pirouette's first key is a pose 177 deg from the next, a snap the
# take (easing in, so source time crawls) plays over its first 0.3 s; under the true warp the
# simulator's own noiseless force and the take differ by 0.024 g there, the resynthesis and the
# take by 0.27 g (bench/retiming_oracle.py --curves). At 8 Hz: 0.15 g there, and the truth's
# cost 0.0597 -> 0.0409 (ours was 0.0427). 8 Hz is the simulator's own smoothing of motion
# capture (sim.bvh bvh_smooth_hz), so the bench favours it; 7-10 Hz all resynthesise the bench's
# takes closer than 6, and 10 Hz too meets dtw's p95 in all 20 cases of seeds 1-4 (max 40 ms).
SOURCE_SMOOTH_HZ = 8.0
# the turn channels beside |a| - 1 (peaks.turn_curve): the specific force low-passed at TURN_HZ
# before its turn rate (the slow tilt of a limb: on the bench's walk at 3x seed 4, under the
# true warp, the take's and the animation's curves correlate 0.99 at 1-2 Hz, 0.90-0.92 at 6 Hz,
# where the jerk of the motion itself, which the two smooth differently, dominates), weighted
# by TURN_WEIGHT (g per g/s). Over the bench's motion |a| - 1 averages 0.34 g and the turn rate
# 1.6 g/s: 0.4 gives the turn channel about twice the level of |a| - 1, while in the stillness
# its noise (0.03 g/s) weighs 0.012 g. Chosen on seeds 1-4 among 0.1-0.6 at 1-6 Hz (and
# per-pair levels, which did worse); 0 turns the channels off.
TURN_HZ = 1.5
TURN_WEIGHT = 0.4
# the clip "moves" at its first (last) key when a paired point's step there is at least
# EASE_MOVING of its median step: then a performer who starts (stops) at rest eases in (out),
# and dtw tries eased ends (dtw_polish.ease_ends; on the bench every clip moves at its start, and
# at its end but the pirouette slowed 2x, whose points there step 0.13-0.40 of their median,
# the others 0.59 or more)
EASE_MOVING = 0.5
# ... and an eased end comes to rest this far past the clip's last key (keys): a clip cut from a
# motion ends somewhere within the key after its last one (the bench's clips: 0-1 key early, so
# the truth reaches the last key up to 0.3 s before its ease ends); half a key is the middle
# (bench seeds 1-4, walk 2x arms: p95 80 / 40 / 146 / 77 -> 25 / 22 / .. ms for seeds 2 / 4)
REST_BEYOND_KEYS = 0.5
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


def moving_ends(points_m: np.ndarray) -> tuple[bool, bool]:
    """Whether the clip moves at its first and at its last key (EASE_MOVING)."""
    steps = np.linalg.norm(np.diff(points_m, axis=0), axis=2)  # (F - 1, P)
    if len(steps) < 3:
        return False, False
    med = np.maximum(np.median(steps, axis=0), 1e-12)
    return bool(np.max(steps[0] / med) >= EASE_MOVING), bool(np.max(steps[-1] / med) >= EASE_MOVING)


class _Problem:
    """The take's curves on a uniform grid and the animation to resynthesise on it."""

    def __init__(self, anim: Animation, take: Take, sensors: list[int]):
        self.anim = anim
        self.eases = moving_ends(anim.points_m)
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
        self.pairs = len(sensors)  # the |a| - 1 channels come first, the turn channels after
        self.raw_measured = m
        self.measured = soft_clip(self._smooth(m))
        if TURN_WEIGHT > 0:  # each sensor's 3 axes on the grid (as |a| - 1), its turn channel
            turns = []
            for j, s in enumerate(sensors):
                f = np.column_stack(
                    [
                        np.interp(self.t, take.t_s[good] + late_s[j], take.a_g[good, s - 1, k])
                        for k in range(3)
                    ]
                )
                turns.append(self._turn(f))
            self.measured = np.column_stack([self.measured, *turns])

    def _turn(self, f: np.ndarray) -> np.ndarray:
        """The turn channel of a specific force (N, 3) in g on the grid, in a sensor's or a
        bone's frame (peaks.turn_curve), weighted and soft-clipped."""
        return soft_clip(TURN_WEIGHT * turn_curve(f, self.rate_hz, TURN_HZ, COMPARE_HZ))

    def _smooth(self, x: np.ndarray) -> np.ndarray:
        return lowpass_zero_phase(x, min(COMPARE_HZ, 0.45 * self.rate_hz), self.rate_hz)

    def synthesise(
        self, source_t: np.ndarray, keyed: bool = False, turns: bool = True
    ) -> np.ndarray:
        """The animation's |d²x/dt² − g|/g − 1 (N, P) on the grid, shown at source_t (N,), and
        its turn channels beside (N, 2P) unless ``keyed`` or not ``turns``.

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
        out = soft_clip(self._smooth(out))
        if not (TURN_WEIGHT <= 0 or keyed or not turns):
            R = self.anim.bone_rot_at(source_t)  # (N, P, 3, 3) global <- bone
            channels = [
                self._turn(bone_specific_force_g(p[:, j], R[:, j], self.rate_hz))
                for j in range(p.shape[1])
            ]
            out = np.column_stack([out, *channels])
        return out

    def smooth_on_source_clock(self, pace: float) -> None:
        """Low-pass the animation's points on its own clock at SOURCE_SMOOTH_HZ of real time,
        given its pace (source s per take s): a body at real speed moves smoothly (the
        simulator smooths motion capture so), while a slowed clip keyed at 30 fps carries
        key-to-key kinks that, where the take eases in or out, the take's clock slows into
        the compared band."""
        pts = points_on_source_clock(self.anim.points_m, 1.0 / self.anim.bvh.frame_time_s, pace)
        if pts is not None:
            self._spline = CubicSpline(self.anim.key_t_s, pts, axis=0)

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
            self.eases,
            REST_BEYOND_KEYS * self.anim.bvh.frame_time_s,
        )

    def uniform(self, start_s: float, end_s: float) -> np.ndarray:
        return (self.t - start_s) * (self.anim.duration_s / (end_s - start_s))

    def cost(self, source_t: np.ndarray) -> float:
        return float(np.mean(np.abs(self.measured - self.synthesise(source_t))))

    def envelope(self, x: np.ndarray) -> np.ndarray:
        return lowpass_zero_phase(np.abs(x), min(ACTIVE_HZ, 0.45 * self.rate_hz), self.rate_hz)


def points_on_source_clock(points_m: np.ndarray, key_hz: float, pace: float) -> np.ndarray | None:
    """The clip's points (F, P, 3) low-passed on its own clock at SOURCE_SMOOTH_HZ of real time
    under ``pace`` (source s per take s), their velocity kept at the ends
    (lowpass_keeping_ends); None where there is nothing to low-pass (a cutoff at or above 0.45 of
    the key rate, fewer than 13 keys). TypeScript twin: web/src/ui/retimeDtw.ts
    pointsOnSourceClock (shared/vectors/mocap.source_clock)."""
    if SOURCE_SMOOTH_HZ <= 0 or pace <= 0:
        return None
    cutoff = SOURCE_SMOOTH_HZ / pace
    if cutoff >= 0.45 * key_hz or len(points_m) < 13:
        return None
    return lowpass_keeping_ends(points_m, cutoff, key_hz)


def lowpass_keeping_ends(x: np.ndarray, cutoff_hz: float, rate_hz: float) -> np.ndarray:
    """lowpass_zero_phase of x (n, ...) along axis 0, each end extended first by its point
    reflection (2 x[0] - x[k]), so a point that moves at the first (last) key keeps its
    velocity there: the plain filter starts and ends at rest, which stops a clip cut
    mid-motion at its ends (a deceleration no body makes, and no simulated take shows)."""
    n = len(x)
    pad = min(n - 1, int(np.ceil(3.0 * rate_hz / cutoff_hz)))
    if pad < 1:
        return lowpass_zero_phase(x, cutoff_hz, rate_hz)
    head = 2.0 * x[0] - x[pad:0:-1]
    tail = 2.0 * x[-1] - x[-2 : -pad - 2 : -1]
    y = lowpass_zero_phase(np.concatenate([head, x, tail]), cutoff_hz, rate_hz)
    return y[pad : pad + n]


def _combined_peaks(x: np.ndarray, t: np.ndarray, rate_hz: float):
    """Peaks of |a| - 1 (N, P) summed over the pairs."""
    return find_curve_peaks(x.sum(axis=1), rate_hz, t, PeakSettings(smooth_hz=0.0))


def clip_curves(anim: Animation) -> np.ndarray:
    """The clip's specific force − 1 (M, P) at the paired points on its own key clock (scale-free
    activity, which needs no warp: find_spans, still_ends)."""
    key_hz = 1.0 / anim.bvh.frame_time_s
    return np.column_stack(
        [
            point_specific_force_g(anim.points_m[:, j], key_hz) - 1.0
            for j in range(anim.points_m.shape[1])
        ]
    )


def check_peaks(prob: _Problem, start: float, end: float, take_name: str, anim_name: str) -> None:
    """UserError when either side has no peaks to retime from (issue 14 item 6); the
    animation's are looked for on the take's clock, under the uniform stretch."""
    if _combined_peaks(prob.measured[:, : prob.pairs], prob.t, prob.rate_hz).index.size == 0:
        raise UserError(
            f"no acceleration peaks in {take_name} at the paired sensors: the take hardly moves "
            "there; is it the take acted for this animation, and are the pairs right?"
        )
    synth = prob.synthesise(prob.uniform(start, end), turns=False)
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
    within PAIR_AGREE_S (auto_pairs_from, on the problem's curves)."""
    return auto_pairs_from(
        prob.t,
        prob.measured[:, : prob.pairs],  # the |a| - 1 channels, one per sensor pair
        lambda src: prob.synthesise(src, keyed=True),  # keyed: |a| - 1 alone
        prob.rate_hz,
        prob.anim.duration_s,
        start,
        end,
        pins,
        placed_by,
    )


def auto_pairs_from(
    t: np.ndarray,
    measured: np.ndarray,
    synthesise_keyed: Callable[[np.ndarray], np.ndarray],
    rate_hz: float,
    duration_s: float,
    start: float,
    end: float,
    pins: list[tuple[float, float]],
    placed_by: np.ndarray | None = None,
) -> list[tuple[float, float, bool]]:
    """auto_pairs over curves: ``measured`` (N, P) the take's |a| − 1 on the grid ``t``, and
    the clip's specific force − 1 (N, P) shown at source times (N,) by ``synthesise_keyed``, both
    as compared (low-passed, soft-clipped); no other channels. The peaks of each summed over
    the pairs, inside (start, end); two rounds of pairing (PAIR_TOLERANCE_S), or one within
    PAIR_AGREE_S under ``placed_by``; the pins kept and winning. What the page's dtw starts
    from too
    (TypeScript twin: web/src/mocap/autoPairs.ts, shared/vectors/mocap.auto_pairs)."""
    S = duration_s
    take_pk = _combined_peaks(measured, t, rate_hz)
    inside = (take_pk.t_s > start) & (take_pk.t_s < end)
    pairs: list[tuple[float, float, bool]] = [(pt, ps, True) for pt, ps in pins]
    rounds = PAIR_TOLERANCE_S if placed_by is None else (PAIR_AGREE_S,)
    for tol in rounds:
        kt, ks = _knots(start, end, S, pairs)
        src = evaluate_warp("linear", kt, ks, t) if placed_by is None else placed_by
        anim_pk = _combined_peaks(synthesise_keyed(src), t, rate_hz)
        a_in = (anim_pk.t_s > start) & (anim_pk.t_s < end)
        idx = propose_pairs(
            take_pk.t_s[inside],
            take_pk.prominence[inside],
            anim_pk.t_s[a_in],
            anim_pk.prominence[a_in],
            tol,
        )
        a_src = np.interp(anim_pk.t_s[a_in], t, src)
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
    key_hz = 1.0 / anim.bvh.frame_time_s
    spans, ends = plan_starts(prob.warp_problem(), clip_curves(anim), key_hz, pins, PIN_GAP_S)
    start, end = spans[0]
    prob.smooth_on_source_clock(anim.duration_s / (end - start))
    prob.ends = ends
    check_peaks(prob, start, end, take_name, anim.path.name)
    S = anim.duration_s
    if method not in ("linear", "smooth", "dtw"):
        raise UserError(f"unknown --method {method!r}: use dtw, smooth or linear")
    pairs = auto_pairs(prob, start, end, pins)
    kt, ks = _knots(start, end, S, pairs)
    # start from the better of the uniform stretch and the smooth warp through the proposed
    # pairs (wrong pairs make the latter worse); from each of the spans found; keep the best
    kt_d, ks_d, passes, (a, b) = best_of_starts(
        prob.warp_problem(), spans, pins, evaluate_warp("smooth", kt, ks, prob.t)
    )
    dtw = Retiming("dtw", float(kt_d[0]), float(kt_d[-1]), kt_d, ks_d, pairs, passes, a, b)
    # the pairs a user sees (and linear / smooth go through): peaks paired under the dtw warp
    dtw.pairs = auto_pairs(prob, dtw.start_s, dtw.end_s, pins, dtw.source_at(prob.t))
    if method == "dtw":
        return dtw
    kt, ks = _knots(dtw.start_s, dtw.end_s, S, dtw.pairs)
    # from each end of the span to its nearest pair: the dtw warp (no pair says how the take
    # got there; a straight line is wrong where the performer eases in or out)
    kt, ks = through_ends(kt, ks, dtw.knot_t_s, dtw.knot_source_s)
    return Retiming(method, dtw.start_s, dtw.end_s, kt, ks, dtw.pairs, 0, start, end)
