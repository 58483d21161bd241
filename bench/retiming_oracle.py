"""Where dtw's misses come from (issue 14): `accmocap retime`'s dtw with a piece of the truth given.

Not part of `make bench`: an attribution tool for bench/retiming.py's cases. For each case and
seed it runs the dtw of `retime` as is, and with the truth's help:

- ``ends``: the span's ends pinned where the truth shows the clip's first and last frame (the
  DTW passes, the polish and the pace at the ends all keep them there);
- ``start``: the polish started from the true warp (the usual ends);
- ``both``: both;

and prints each one's median / p95 timing error (ms on the take's clock, as bench/retiming.py
measures it) and its cost (the mean |difference| the polish minimises), beside the truth's cost.
A case whose p95 the ends fix is the span finder's; one the true start fixes but the ends do not
is the search's; where the truth costs more than ours, the cost itself is wrong.

With ``--curves SECONDS``, instead: where the cost is wrong. Under the true warp, each channel
(|a| - 1 and the turn channels) three ways: the take as decoded, the simulator's own noiseless
specific force at the paired sensors (as the take's curves are made: low-passed, soft-clipped),
and dtw's resynthesis of the clip; the mean |difference| of each two, over the first SECONDS of
the motion and over the whole take, then the three side by side every 0.1 s of the first
SECONDS. Take and noiseless apart: the sensor chain (board, sound card, decoder); noiseless and
resynthesis apart: the model of the clip's motion.

`.venv/bin/python bench/retiming_oracle.py --work /tmp/w --cases arms --seeds 2,4` (the takes
are those bench/retiming.py left in --work; missing ones are simulated).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "server"))

import retiming as B
from accmocap.commands.retime import parse_pairs
from accmocap.mocap import dtw as D
from accmocap.mocap import dtw_polish as P
from accmocap.mocap.dtw import warp_knots
from accmocap.mocap.dtw_span import best_of_starts, plan_starts
from accmocap.retime import retime as R
from accmocap.retime.animation import load_animation
from accmocap.retime.take import load_take


@contextlib.contextmanager
def pinned_ends(rows: tuple[int, int]):
    """dtw_pass and keep_within_ends patched so the warp leaves 0 at rows[0] and reaches the
    clip's end at rows[1], exactly."""
    lo, hi = rows
    pass0, within0 = D.dtw_pass, P.keep_within_ends

    def dtw_pass(t_s, measured, synthesised, source_t, duration_s, pins, band, pen, hz, ends):
        n = len(t_s)
        src = np.asarray(source_t, dtype=np.float64)
        offset = D.banded_dtw(measured, synthesised, band, [], step_penalty=pen)
        matched = src[np.clip(np.arange(n) + offset, 0, n - 1)]
        anchors = [(lo, 0.0), (hi, duration_s)]
        return D.monotone_warp(t_s, matched, anchors, hz), lo, hi

    def keep_within_ends(prob, src):
        S, t = prob.duration_s, prob.t
        out = src
        r0, r1 = D.warp_ends(out, S)
        b, new_b = float(t[r1]), float(t[hi])
        p = max(float(t[r0]), min(b, new_b) - P.END_JOIN_S)
        if new_b - p > 0.05 and b - p > 0.05:
            old = np.where(t > p, p + (t - p) * (b - p) / (new_b - p), t)
            out = np.interp(old, t, out)
        r0, r1 = D.warp_ends(out, S)
        a, new_a = float(t[r0]), float(t[lo])
        p = min(float(t[r1]), max(a, new_a) + P.END_JOIN_S)
        if p - new_a > 0.05 and p - a > 0.05:
            old = np.where(t < p, p - (p - t) * (p - a) / (p - new_a), t)
            out = np.interp(old, t, out)
        return out

    D.dtw_pass, P.keep_within_ends = dtw_pass, keep_within_ends
    try:
        yield
    finally:
        D.dtw_pass, P.keep_within_ends = pass0, within0


def errors(kt, ks, t_fine, s_fine, fps=30.0):
    n = int(np.ceil((kt[-1] - kt[0]) * fps - 1e-6)) + 1
    t = kt[0] + np.arange(n) / fps
    return B.timing_errors_ms(t, np.interp(t, kt, ks), t_fine, s_fine)


def problem(work: Path, case, seed: int):
    """The case's take and clip (simulated once into ``work``) set up as retime sets them up:
    the problem, its start spans found and the clip smoothed on its own clock for the first."""
    _, motion, pace, tag = B.case_setup(work, case, seed)
    if not (work / f"{tag}.csv").exists():
        B.one_case(work, case, seed, ())
    pp = parse_pairs(case[3])
    sensors = [p.sensor for p in pp]
    anim = load_animation(work / f"{tag}.bvh", pp)
    take = load_take(work / f"{tag}.csv", None, sensors)
    prob = R._Problem(anim, take, sensors)
    key_hz = 1.0 / anim.bvh.frame_time_s
    spans, ends = plan_starts(prob.warp_problem(), R.clip_curves(anim), key_hz, [], R.PIN_GAP_S)
    prob.smooth_on_source_clock(anim.duration_s / (spans[0][1] - spans[0][0]))
    return motion, pace, tag, anim, take, sensors, prob, ends


def one(work: Path, case, seed: int) -> None:
    motion, pace, tag, anim, take, sensors, prob, ends = problem(work, case, seed)
    S = anim.duration_s
    duration = motion.stop_s + 1.5
    t_fine = np.arange(0.0, duration, 0.0005)
    s_fine = np.minimum(pace.source(motion.motion_time(t_fine)), S)
    prob.ends = ends
    truth = np.minimum(pace.source(motion.motion_time(prob.t)), S)
    wp = prob.warp_problem()
    true_rows = D.warp_ends(truth, S)
    true_span = (float(prob.t[true_rows[0]]), float(prob.t[true_rows[1]]))

    res = R.retime(anim, take, sensors, "dtw")
    runs = {"as is": (res.knot_t_s, res.knot_source_s)}
    pairs_guess = None
    with pinned_ends(true_rows):
        kt, ks, _, _ = best_of_starts(wp, [true_span], [], pairs_guess)
        runs["ends"] = (kt, ks)
    dense, _ = P.polished_dtw_warp(wp, truth, [])
    runs["start"] = warp_knots(prob.t, dense, S, [])
    with pinned_ends(true_rows):
        dense, _ = P.polished_dtw_warp(wp, truth, [])
        runs["both"] = warp_knots(prob.t, dense, S, [])
    cells = []
    for label, (kt, ks) in runs.items():
        e = errors(kt, ks, t_fine, s_fine)
        c = wp.cost(np.interp(prob.t, kt, ks))
        cells.append(f"{label} {np.median(e):5.1f}/{np.percentile(e, 95):6.1f} c{c:.4f}")
    print(
        f"{tag:22s} span {true_span[0]:.3f}-{true_span[1]:.3f} ours {res.start_s:.3f}-"
        f"{res.end_s:.3f} ends-rows {ends} truth c{wp.cost(truth):.4f} | " + " | ".join(cells),
        flush=True,
    )


def curves(work: Path, case, seed: int, first_s: float) -> None:
    """--curves: take, noiseless truth and resynthesis under the true warp (see above)."""
    motion, pace, tag, anim, _, sensors, prob, _ = problem(work, case, seed)
    S = anim.duration_s
    truth = np.minimum(pace.source(motion.motion_time(prob.t)), S)
    n = prob.pairs
    f = motion.specific_force_g(prob.t)[:, [s - 1 for s in sensors]]  # (N, P, 3), sensor frame
    noiseless = np.column_stack(
        [
            P.soft_clip(prob._smooth(np.linalg.norm(f, axis=2) - 1.0)),
            *[prob._turn(f[:, j]) for j in range(n)],
        ]
    )
    take, ours = prob.measured, prob.synthesise(truth)
    first = prob.t < prob.t[int(np.argmax(truth > 0))] + first_s
    print(f"{tag}: under the true warp, cost {prob.cost(truth):.4f}; mean |difference|")
    for label, cols in (("|a| - 1", slice(0, n)), ("turn", slice(n, 2 * n))):
        for where, rows in ((f"first {first_s:g} s", first), ("all", slice(None))):
            d = [
                np.mean(np.abs(x[rows, cols] - y[rows, cols]))
                for x, y in ((take, noiseless), (take, ours), (noiseless, ours))
            ]
            print(
                f"  {label:7s} {where:11s} take-noiseless {d[0]:.4f}  take-resynthesis {d[1]:.4f}"
                f"  noiseless-resynthesis {d[2]:.4f}"
            )
    print("  t (s from the motion's start), source t; per channel take / noiseless / resynthesis")
    t0 = prob.t[int(np.argmax(truth > 0))]
    for i in np.flatnonzero(first)[:: max(1, round(0.1 * prob.rate_hz))]:
        cells = " ".join(
            f"{take[i, j]:+.3f}/{noiseless[i, j]:+.3f}/{ours[i, j]:+.3f}" for j in range(2 * n)
        )
        print(f"  {prob.t[i] - t0:6.3f} {truth[i]:7.4f} | {cells}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--cases", default="arms")
    ap.add_argument("--seeds", default="2,4")
    ap.add_argument(
        "--curves",
        type=float,
        metavar="SECONDS",
        help="compare take, noiseless truth and resynthesis under the true warp instead",
    )
    args = ap.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    for case in B.CASES:
        if any(w in case[0] for w in args.cases.split(",")):
            for seed in [int(s) for s in args.seeds.split(",")]:
                if args.curves:
                    curves(args.work, case, seed, args.curves)
                else:
                    one(args.work, case, seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
