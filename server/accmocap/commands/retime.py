"""`accmocap retime ANIM.bvh TAKE.wav|frames.csv [--range ranges.json] --pair JOINT=SENSOR ...
[--method dtw|smooth|linear] [--fps 30] -o OUT.bvh [--map map.csv]` (issue 14)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from accmocap.errors import UserError

if TYPE_CHECKING:
    from accmocap.retime.animation import SensorPair

HELP = "retime an animation (BVH) to a take acted at real speed, from acceleration peaks"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("animation", type=Path, help="the animation to retime (BVH)")
    p.add_argument("take", type=Path, help="the take acted at real speed: a WAV or a frames.csv")
    p.add_argument(
        "--range",
        dest="range_file",
        type=Path,
        help="ranges.json from `accmocap calibrate-range` (needed unless frames.csv is in g)",
    )
    p.add_argument(
        "--pair",
        action="append",
        default=[],
        metavar="JOINT=SENSOR",
        required=True,
        help="sensor SENSOR (1-5) rides on the bone that starts at JOINT (repeatable)",
    )
    p.add_argument(
        "--method",
        choices=("dtw", "smooth", "linear"),
        default="dtw",
        help="dtw (default): aligned on the whole curves; smooth: monotone cubic through the "
        "paired peaks; linear: piecewise linear between them (the paper)",
    )
    p.add_argument("--fps", type=float, default=30.0, help="frame rate of the output (default 30)")
    p.add_argument("-o", "--output", type=Path, required=True, help="the retimed BVH to write")
    p.add_argument("--map", type=Path, help="write t,source_t per output frame (take clock)")
    p.add_argument("--quiet", action="store_true", help="no summary on stderr")


def parse_pairs(specs: list[str]) -> list[SensorPair]:
    from accmocap.retime.animation import SensorPair

    pairs = []
    for spec in specs:
        joint, sep, sensor = spec.partition("=")
        if not sep or not joint.strip() or not sensor.strip().isdigit():
            raise UserError(f"--pair {spec!r}: write it JOINT=SENSOR, e.g. --pair RightLeg=4")
        pairs.append(SensorPair(joint.strip(), int(sensor)))
    if len({p.sensor for p in pairs}) < len(pairs):
        raise UserError("each sensor can be paired once: two --pair options name the same sensor")
    return pairs


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from accmocap.commands.outputs import Outputs
    from accmocap.retime.animation import load_animation
    from accmocap.retime.bvh_resample import write_retimed_bvh
    from accmocap.retime.retime import retime
    from accmocap.retime.take import load_take

    if not args.fps > 0:
        raise UserError("--fps must be a positive number of frames per second")
    pairs = parse_pairs(args.pair)
    sensors = [p.sensor for p in pairs]
    inputs = [args.animation, args.take, args.range_file]
    with Outputs(inputs) as outputs:
        # both outputs checked before a take is decoded, and both written or neither
        out_part = outputs.add("-o", args.output, "retimed.bvh")
        map_part = outputs.add("--map", args.map, "map.csv")
        anim = load_animation(args.animation, pairs)  # quick: joint errors before the take
        take = load_take(args.take, args.range_file, sensors)
        result = retime(anim, take, sensors, args.method, take_name=args.take.name)
        # frames from the first matched instant until one at or after the last, so the output
        # both starts on the animation's first frame and reaches its last
        n = int(np.ceil((result.end_s - result.start_s) * args.fps - 1e-6)) + 1
        t = result.start_s + np.arange(n) / args.fps
        source_t = result.source_at(t)
        write_retimed_bvh(args.animation, anim.bvh, source_t, args.fps, out_part)
        if map_part is not None:
            with open(map_part, "w", newline="") as fh:
                fh.write("t,source_t\n")
                fh.writelines(f"{a:.6f},{b:.9f}\n" for a, b in zip(t, source_t, strict=True))
    if not args.quiet:
        print(
            f"{args.output}: {n} frames at {args.fps:g} fps, take {result.start_s:.3f}-"
            f"{result.end_s:.3f} s <- animation 0-{anim.duration_s:.3f} s; method "
            f"{result.method}, {len(result.pairs)} pairs"
            + (f", {result.passes} DTW passes" if result.method == "dtw" else ""),
            file=sys.stderr,
        )
    return 0
