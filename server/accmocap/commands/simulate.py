"""`accmocap simulate`: a simulated board recording (WAV) with its truth (CSV + sidecar JSON)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from accmocap.errors import UserError

HELP = "write a simulated board recording (WAV) and its truth, for a motion and a sound card"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from accmocap.sim import PROFILES, describe_parameters

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = "parameters for --set (default, unit):\n" + describe_parameters()
    parser.add_argument(
        "--motion",
        default="static",
        help="static | sweep | calibration | wave | bvh:FILE.bvh (default static)",
    )
    parser.add_argument(
        "--template",
        choices=("upper_body", "one_arm", "legs"),
        help="the wizard's skeleton template the sensors sit on, s1 on its first bone: "
        "calibration then performs the wizard's poses for it, wave and bvh: move its bones",
    )
    parser.add_argument(
        "--profile", default="ideal", help=f"sound card: {' | '.join(PROFILES)} (default ideal)"
    )
    parser.add_argument("--duration", type=float, default=10.0, help="seconds (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one simulator parameter (repeatable); see the list below",
    )
    parser.add_argument("-o", "--output", required=True, help="the WAV file to write")
    parser.add_argument("--truth", help="truth.csv to write (its sidecar JSON goes beside it)")


def run(args: argparse.Namespace) -> int:
    from accmocap.commands.outputs import Outputs
    from accmocap.sim import simulate
    from accmocap.sim.params import parse_set_options
    from accmocap.sim.simulation import sidecar_path

    overrides = parse_set_options(args.overrides)
    out, truth = Path(args.output), Path(args.truth) if args.truth else None
    with Outputs() as outputs:  # checked before the simulation, which can take minutes
        wav_part = outputs.add("-o", out, "take.wav")
        truth_part = outputs.add("--truth", truth, "truth.csv")
        side = sidecar_path(truth) if truth else None
        side_part = outputs.add("--truth's sidecar", side, "truth.json")
        sim = simulate(
            args.motion, args.profile, args.duration, args.seed, overrides, args.template
        )
        bar = None
        progress = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            bar = tqdm(
                total=sim.n_samples, unit="sample", unit_scale=True, desc="simulate", leave=False
            )

            def progress(done: int, total: int) -> None:
                bar.update(done - bar.n)

        try:
            sim.write(out, truth, progress, into=(wav_part, truth_part, side_part))
        except RuntimeError as exc:  # libsndfile
            raise UserError(f"cannot write {args.output}: {exc}") from None
        finally:
            if bar is not None:
                bar.close()
    print(
        f"{args.output}: {sim.n_samples / sim.sample_rate:.2f} s at {sim.sample_rate} Hz, "
        f"cycle {sim.board.cycle_hz:.3f} Hz, profile {args.profile}, motion {args.motion}"
        + (f", template {args.template}" if args.template else "")
        + (f", truth {args.truth}" if args.truth else "")
    )
    return 0
