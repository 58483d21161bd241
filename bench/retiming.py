"""Retiming accuracy and speed (issue 14 item 5): `accmocap retime` against a known warp.

Real motion capture (fixtures/motions: the CMU walk and the pirouette) is slowed 2-3x with a
pace that drifts by +-30 % (source time s = A(m) of motion time m, A' = k (1 + 0.3 sin(...)))
and keyed at 30 fps: that is the animation. The take is the same file simulated at real speed
(`accmocap simulate --motion bvh:...`, which eases in and out over a second) through a
sound-card profile, decoded with a range calibration made from a simulated sweep of the same
board. The known warp is s_true(t) = A(motion_time(t)). Each method's map.csv gives the source
time shown at each output frame; its timing error is how far, on the take's clock, that frame
is from the times at which the truth shows the same source time (0 inside a hold). Beside
them: a uniform stretch over the exact motion span.

Speed: a 10-minute take (frames in g from the simulator's truth, the walk played back and
forth) and its 2.5x slowed animation, through `accmocap retime` in-process, timed.

`.venv/bin/python bench/retiming.py [--quick]` writes bench/out/retiming.md.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
OUT = HERE / "out"
MOTIONS = REPO / "fixtures" / "motions"
sys.path.insert(0, str(REPO / "server"))

import functools
import operator

from accmocap.cli import main as cli
from accmocap.decode.result import write_frames_csv
from accmocap.retime.bvh_resample import resample_channels
from accmocap.sim.bvh import BvhMotion, parse_bvh

KEY_FPS = 30.0
DRIFT = 0.3
PROFILE = "usb"
METHODS = ("linear", "smooth", "dtw")
EASED = "dtw, eases excluded"

# name, file, the simulator's five bones, pairs (JOINT=SENSOR), slow-down, drift periods, phase
CASES = [
    (
        "walk 2.5x",
        "cmu-07_01-walk.bvh",
        "Spine,RightUpLeg,RightLeg,LeftUpLeg,LeftLeg",
        ["RightLeg=3", "LeftLeg=5", "RightUpLeg=2"],
        2.5,
        1.0,
        0.0,
    ),
    (
        "walk 3x",
        "cmu-07_01-walk.bvh",
        "Spine,RightUpLeg,RightLeg,LeftUpLeg,LeftLeg",
        ["RightLeg=3", "LeftLeg=5"],
        3.0,
        1.5,
        2.0,
    ),
    (
        "walk 2x, arms",
        "cmu-07_01-walk.bvh",
        "",
        ["RightForeArm=3", "LeftForeArm=5", "Spine=1"],
        2.0,
        0.8,
        4.0,
    ),
    (
        "pirouette 2.5x",
        "pirouette.bvh",
        "",
        ["rforearm=3", "lforearm=5", "chest=1"],
        2.5,
        1.2,
        1.0,
    ),
    (
        "pirouette 2x",
        "pirouette.bvh",
        "chest,rthigh,rshin,lthigh,lshin",
        ["rshin=3", "lshin=5", "chest=1"],
        2.0,
        2.0,
        3.0,
    ),
]


class Pace:
    """s = A(m): the slowed animation's time of motion time m; A' = k (1 + DRIFT sin)."""

    def __init__(self, k: float, motion_s: float, periods: float, phase: float):
        self.m = np.linspace(0.0, motion_s, 20001)
        w = 2 * np.pi * periods / motion_s
        speed = k * (1.0 + DRIFT * np.sin(w * self.m + phase))
        self.s = np.concatenate(
            [[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(self.m))]
        )

    def source(self, m: np.ndarray) -> np.ndarray:
        return np.interp(m, self.m, self.s)

    def motion(self, s: np.ndarray) -> np.ndarray:
        return np.interp(s, self.s, self.m)


def write_bvh(src: Path, bvh, values: np.ndarray, fps: float, out: Path) -> None:
    head = src.read_text().partition("MOTION")[0].rstrip() + "\n"
    rows = "".join(" ".join(f"{v:.5f}" for v in r) + "\n" for r in values)
    out.write_text(f"{head}MOTION\nFrames: {len(values)}\nFrame Time: {1 / fps:.7f}\n{rows}")


def slowed_animation(src: Path, pace: Pace, out: Path) -> float:
    """The clip slowed by the pace, keyed at KEY_FPS; returns its length S (s)."""
    bvh = parse_bvh(src)
    n = int(np.floor(pace.s[-1] * KEY_FPS))
    s_keys = np.arange(n + 1) / KEY_FPS
    write_bvh(src, bvh, resample_channels(bvh, pace.motion(s_keys)), KEY_FPS, out)
    return float(s_keys[-1])


def timing_errors_ms(t: np.ndarray, shown: np.ndarray, t_fine: np.ndarray, s_fine: np.ndarray):
    """Per frame: distance on the take's clock from t to the truth's times showing `shown`."""
    lo = t_fine[np.clip(np.searchsorted(s_fine, shown - 1e-9, "left"), 0, len(t_fine) - 1)]
    hi = t_fine[np.clip(np.searchsorted(s_fine, shown + 1e-9, "right") - 1, 0, len(t_fine) - 1)]
    return 1000.0 * np.maximum(0.0, np.maximum(lo - t, t - hi))


def run_cli(*args: str) -> None:
    code = cli([str(a) for a in args])
    if code != 0:
        raise SystemExit(f"accmocap {' '.join(map(str, args))} failed with {code}")


def range_calibration(work: Path, seed: int) -> Path:
    sweep, ranges = work / f"sweep{seed}.wav", work / f"ranges{seed}.json"
    if not ranges.exists():
        run_cli(
            "simulate",
            "--motion",
            "sweep",
            "--profile",
            PROFILE,
            "--duration",
            "40",
            "--seed",
            seed,
            "-o",
            sweep,
        )
        run_cli("calibrate-range", sweep, "-o", ranges)
    return ranges


def clean_copy(work: Path, file: str) -> Path:
    """The motion file; the walk without its first frame (cgspeed's near-rest pose, a jump
    no performer makes)."""
    src = MOTIONS / file
    out = work / file
    if not out.exists():
        bvh = parse_bvh(src)
        frames = bvh.frames[1:] if file.startswith("cmu-") else bvh.frames
        write_bvh(src, bvh, frames, 1 / bvh.frame_time_s, out)
    return out


def case_setup(work: Path, case, seed: int) -> tuple[Path, BvhMotion, Pace, str]:
    """A case's motion file, its simulated motion, its pace and the tag its files are named by
    in ``work`` (also for bench/retiming_oracle.py and bench/retiming_pairs.py)."""
    name, file, bones, _pairs, k, periods, phase = case
    src = clean_copy(work, file)
    motion = BvhMotion(str(src), 60.0, seed, {"bones": bones} if bones else {})
    # each seed: another board and another drift of the pace
    pace = Pace(k, motion.end_s, periods * (1 + 0.15 * (seed - 1)), phase + 1.7 * (seed - 1))
    return src, motion, pace, f"{name.replace(' ', '_').replace(',', '')}_{seed}"


def one_case(
    work: Path, case, seed: int, methods: tuple[str, ...] = METHODS
) -> dict[str, np.ndarray]:
    bones, pairs = case[2], case[3]
    src, motion, pace, tag = case_setup(work, case, seed)
    anim = work / f"{tag}.bvh"
    S = slowed_animation(src, pace, anim)
    duration = motion.stop_s + 1.5
    take = work / f"{tag}.wav"
    sim = [
        "simulate",
        "--motion",
        f"bvh:{src}",
        "--profile",
        PROFILE,
        "--duration",
        f"{duration:.3f}",
        "--seed",
        seed,
        "-o",
        take,
    ]
    if bones:
        sim += ["--set", f"bones={bones}"]
    frames = work / f"{tag}.csv"
    if not frames.exists():  # a kept --work folder reuses the take
        run_cli(*sim)
        run_cli("decode", take, "--range", range_calibration(work, seed), "-o", frames, "--quiet")
    t_fine = np.arange(0.0, duration, 0.0005)
    s_fine = np.minimum(pace.source(motion.motion_time(t_fine)), S)
    out: dict[str, np.ndarray] = {}
    t_end = t_fine[np.searchsorted(s_fine, S)]
    t_u = np.arange(0.0, t_end + 1e-9, 1 / 30)
    out["uniform"] = timing_errors_ms(t_u, S * t_u / t_end, t_fine, s_fine)
    for method in methods:
        mp = work / f"{tag}_{method}.csv"
        run_cli(
            "retime",
            anim,
            frames,
            *functools.reduce(operator.iadd, (["--pair", p] for p in pairs), []),
            "--method",
            method,
            "-o",
            work / "out.bvh",
            "--map",
            mp,
            "--quiet",
        )
        m = np.loadtxt(mp, delimiter=",", skiprows=1)
        out[method] = timing_errors_ms(m[:, 0], m[:, 1], t_fine, s_fine)
        if method == "dtw":  # beside it: away from the simulated performer's ease in and out
            mid = (m[:, 0] >= motion.ramp_s) & (m[:, 0] <= motion.end_s)
            out[EASED] = out[method][mid]
    return out


def speed(work: Path, minutes: float) -> tuple[float, int]:
    """Seconds `accmocap retime --method dtw` takes on a take of `minutes`, and its frames."""
    src = clean_copy(work, "cmu-07_01-walk.bvh")
    bvh = parse_bvh(src)
    fwd = bvh.frames
    loop = np.concatenate([fwd, fwd[::-1][1:-1]])
    reps = int(np.ceil(minutes * 60 / (len(loop) * bvh.frame_time_s)))
    long_frames = np.concatenate([loop] * reps)[: int(minutes * 60 / bvh.frame_time_s)]
    long_src = work / "long.bvh"
    write_bvh(src, bvh, long_frames, 1 / bvh.frame_time_s, long_src)
    bones = "Spine,RightUpLeg,RightLeg,LeftUpLeg,LeftLeg"
    motion = BvhMotion(str(long_src), minutes * 60 + 3, 1, {"bones": bones})
    t = np.arange(0.0, motion.stop_s + 1.0, 1 / 59.7)
    f = motion.specific_force_g(t).reshape(len(t), 15)
    f += np.random.default_rng(0).normal(scale=0.003, size=f.shape)
    frames = work / "long.csv"
    write_frames_csv(frames, t, f, np.zeros(len(t), dtype=int))
    pace = Pace(2.5, motion.end_s, 40.0, 0.0)
    anim = work / "long_anim.bvh"
    slowed_animation(long_src, pace, anim)
    t0 = time.perf_counter()
    run_cli(
        "retime",
        anim,
        frames,
        "--pair",
        "RightLeg=3",
        "--pair",
        "LeftLeg=5",
        "--method",
        "dtw",
        "-o",
        work / "long_out.bvh",
        "--quiet",
    )
    return time.perf_counter() - t0, len(t)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="two cases, one seed, a 2-minute take")
    ap.add_argument("--seeds", default="4", help="N (seeds 1..N) or a list: 3,4")
    ap.add_argument("--no-speed", action="store_true")
    ap.add_argument("--cases", help="only the cases whose name contains one of these (a,b)")
    ap.add_argument("--methods", default=",".join(METHODS), help="of linear,smooth,dtw")
    ap.add_argument("--work", type=Path, help="keep the takes in this folder and reuse them")
    args = ap.parse_args()
    cases = CASES[:2] if args.quick else CASES
    if args.cases:
        cases = [c for c in cases if any(w in c[0] for w in args.cases.split(","))]
    seeds = (
        [1]
        if args.quick
        else [int(x) for x in args.seeds.split(",")]
        if "," in args.seeds
        else list(range(1, int(args.seeds) + 1))
    )
    methods = tuple(m for m in METHODS if m in args.methods.split(","))
    OUT.mkdir(exist_ok=True)
    rows, pooled = [], {m: [] for m in ("uniform", *METHODS, EASED)}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        if args.work:
            work = args.work
            work.mkdir(parents=True, exist_ok=True)
        for case in cases:
            for seed in seeds:
                err = one_case(work, case, seed, methods)
                for m, e in err.items():
                    pooled[m].append(e)
                rows.append((f"{case[0]}, seed {seed}", err))
                print(
                    rows[-1][0],
                    {m: f"{np.median(e):.1f}/{np.percentile(e, 95):.1f}" for m, e in err.items()},
                    flush=True,
                )
        took = frames = None
        if not args.no_speed:
            took, frames = speed(work, 2.0 if args.quick else 10.0)
    cols = tuple(m for m in ("uniform", *METHODS, EASED) if pooled[m])
    lines = [
        "# Retiming accuracy (issue 14)",
        "",
        (
            f"Timing error per output frame on the take's clock, ms, median / p95; take simulated "
            f"through the `{PROFILE}` profile and decoded with a range calibration; animation slowed "
            f"2-3x with +-{DRIFT:.0%} pace drift, keyed at {KEY_FPS:g} fps. Target for dtw: "
            "median <= 17 ms, p95 <= 60 ms, never worse than uniform. The last column leaves out "
            "the frames of the take's first and last second, where the simulator's performer "
            "eases in and out (speed falling to 0: there a small error of the animation's time "
            "is a large one on the take's clock)."
        ),
        "",
        "| case | " + " | ".join(cols) + " |",
        "| --- | " + " | ".join("---" for _ in cols) + " |",
    ]
    for label, err in rows:
        cells = [f"{np.median(err[m]):.1f} / {np.percentile(err[m], 95):.1f}" for m in cols]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    allc = [np.concatenate(pooled[m]) for m in cols]
    lines.append(
        "| **all frames** | "
        + " | ".join(f"**{np.median(e):.1f} / {np.percentile(e, 95):.1f}**" for e in allc)
        + " |"
    )
    if took is not None:
        lines += [
            "",
            (
                f"Speed: `accmocap retime --method dtw` (two pairs, whole command: reading both "
                f"files, retiming, writing the BVH) on a {2.0 if args.quick else 10.0:g}-minute take "
                f"({frames} frames): {took:.2f} s (target < 5 s for 10 minutes)."
            ),
        ]
    (OUT / "retiming.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
