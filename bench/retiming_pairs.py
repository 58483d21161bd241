"""Where `linear` and `smooth` lose time (issue 14): the pairs they go through, against the truth.

Not part of `make bench`: an attribution tool beside bench/retiming.py (same cases, same takes:
give it that bench's --work folder). Per case it runs the command line's retiming once (dtw,
then the pairs the page shows, which linear and smooth go through) and prints:
- the pairs: how many, and per pair how far its take time is from the one at which the truth
  shows its source time (ms), and whether it names the wrong peak: the truth maps the take peak
  to a source time, and a pair is wrong when the animation peak nearest that (on the take's
  clock, under the truth) is not the one it names;
- where each method's p95 frames are: before the first pair (the start end), between two
  pairs, or after the last (the end end), as counts of the frames above the case's p95.

`.venv/bin/python bench/retiming_pairs.py --work /tmp/polish17-work [--seeds 1,2] [--cases walk]`
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "server"))

import retiming as bench
from accmocap.commands.retime import parse_pairs
from accmocap.mocap.warp import through_ends
from accmocap.retime import retime as rt
from accmocap.retime.animation import load_animation
from accmocap.retime.take import load_take


def truth(work: Path, case, seed: int):
    """The case's files and its true warp on a fine grid (as bench/retiming.py one_case)."""
    pairs = case[3]
    src, motion, pace, tag = bench.case_setup(work, case, seed)
    anim, frames = work / f"{tag}.bvh", work / f"{tag}.csv"
    if not frames.exists():
        raise SystemExit(f"{frames} is missing: run bench/retiming.py --work {work} first")
    S = bench.slowed_animation(src, pace, work / f"{tag}.check.bvh")
    duration = motion.stop_s + 1.5
    t_fine = np.arange(0.0, duration, 0.0005)
    s_fine = np.minimum(pace.source(motion.motion_time(t_fine)), S)
    return anim, frames, pairs, t_fine, s_fine, S


def true_take_t(s: np.ndarray, t_fine: np.ndarray, s_fine: np.ndarray) -> np.ndarray:
    """The take time at which the truth shows source time s (the middle of a hold)."""
    lo = t_fine[np.clip(np.searchsorted(s_fine, s - 1e-9, "left"), 0, len(t_fine) - 1)]
    hi = t_fine[np.clip(np.searchsorted(s_fine, s + 1e-9, "right") - 1, 0, len(t_fine) - 1)]
    return np.where(hi >= lo, 0.5 * (lo + hi), lo)


def where(t: np.ndarray, pairs_t: np.ndarray) -> np.ndarray:
    """0: before the first pair, len(pairs): after the last, i: between pairs i - 1 and i."""
    return np.searchsorted(pairs_t, t)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--seeds", default="1,2,3,4")
    ap.add_argument("--cases")
    args = ap.parse_args()
    cases = bench.CASES
    if args.cases:
        cases = [c for c in cases if any(w in c[0] for w in args.cases.split(","))]
    seeds = [int(x) for x in args.seeds.split(",")]
    for case in cases:
        for seed in seeds:
            anim_p, frames, pair_specs, t_fine, s_fine, S = truth(args.work, case, seed)
            sp = parse_pairs(pair_specs)
            sensors = [p.sensor for p in sp]
            anim = load_animation(anim_p, sp)
            take = load_take(frames, None, sensors)
            dtw = rt.retime(anim, take, sensors, "dtw")
            kt, ks = rt._knots(dtw.start_s, dtw.end_s, anim.duration_s, dtw.pairs)
            kt, ks = through_ends(kt, ks, dtw.knot_t_s, dtw.knot_source_s)  # as retime does
            lin = rt.Retiming("linear", dtw.start_s, dtw.end_s, kt, ks, dtw.pairs)
            smooth = rt.Retiming("smooth", lin.start_s, lin.end_s, lin.knot_t_s, lin.knot_source_s)
            res = {"linear": lin, "smooth": smooth}
            pt = np.array([p[0] for p in lin.pairs])
            ps = np.array([p[1] for p in lin.pairs])
            off = 1000.0 * (pt - true_take_t(ps, t_fine, s_fine)) if pt.size else pt
            # the animation's peaks as the truth places them on the take's clock (keyed, as
            # pairs are made): a pair is wrong when the animation peak nearest its source time
            # is not the one nearest the truth's source time at its take peak
            prob = rt._Problem(anim, take, sensors)
            s_true = np.interp(prob.t, t_fine, s_fine)
            apk = rt._combined_peaks(prob.synthesise(s_true, keyed=True), prob.t, prob.rate_hz)
            a_src = np.interp(apk.t_s, prob.t, s_true)
            if pt.size and a_src.size:
                named = np.argmin(np.abs(a_src[None, :] - ps[:, None]), axis=1)
                meant = np.argmin(
                    np.abs(a_src[None, :] - np.interp(pt, t_fine, s_fine)[:, None]), axis=1
                )
                wrong = named != meant
            else:
                wrong = np.zeros(pt.size, bool)
            n = int(np.ceil((lin.end_s - lin.start_s) * 30 - 1e-6)) + 1
            t = lin.start_s + np.arange(n) / 30
            print(
                f"{case[0]} s{seed}: {pt.size} pairs, span {lin.start_s:.2f}-{lin.end_s:.2f} s "
                f"(truth {t_fine[np.searchsorted(s_fine, 1e-9)]:.2f}-"
                f"{t_fine[np.searchsorted(s_fine, S - 1e-9)]:.2f}), first pair "
                f"{pt[0] if pt.size else float('nan'):.2f}, last {pt[-1] if pt.size else float('nan'):.2f}"
            )
            print(
                "   pair offsets ms: "
                + " ".join(f"{o:+.0f}{'!' if w else ''}" for o, w in zip(off, wrong, strict=True))
            )
            # how far each pair's take peak is from where the dtw warp shows its source time
            agree = 1000.0 * (pt - np.interp(ps, dtw.knot_source_s, dtw.knot_t_s))
            print(
                "   take peak - dtw's time of its source, ms: "
                + " ".join(f"{a:+.0f}" for a in agree)
            )
            for m, r in res.items():
                e = bench.timing_errors_ms(t, r.source_at(t), t_fine, s_fine)
                p95 = np.percentile(e, 95)
                seg = where(t[e >= p95], pt)
                start_n = int(np.sum(seg == 0))
                end_n = int(np.sum(seg == pt.size))
                mid = seg[(seg > 0) & (seg < pt.size)]
                print(
                    f"   {m}: {np.median(e):.1f} / {p95:.1f} ms; frames >= p95: {start_n} before "
                    f"the first pair, {end_n} after the last, {mid.size} between pairs "
                    f"{sorted(set(mid.tolist()))}; max {e.max():.0f} ms at {t[np.argmax(e)]:.2f} s"
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
