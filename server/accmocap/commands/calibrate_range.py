"""`accmocap calibrate-range SWEEP.wav -o ranges.json [--method ellipsoid|minmax] [--board b.json]`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from accmocap.commands.progress import progress_bar

HELP = "range-calibrate the five sensors from a sweep recording (turned through all orientations)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", type=Path, help="the sweep recording (stereo WAV)")
    p.add_argument("-o", "--output", type=Path, required=True, help="ranges.json to write")
    p.add_argument(
        "--method",
        default="ellipsoid",
        help="ellipsoid (offset, scale and cross-axis terms; the default) or minmax (the paper's)",
    )
    p.add_argument(
        "--board",
        type=Path,
        help="the board's profile (shared/boards/*.json): tells the data polarity, and the start "
        "edge of a take too still to tell it",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def run(args: argparse.Namespace) -> int:
    from accmocap.board_profile import load_board
    from accmocap.commands.outputs import Outputs
    from accmocap.decode import decode_file
    from accmocap.errors import UserError
    from accmocap.mocap.range_cal import METHODS, calibrate_range

    if args.method not in METHODS:
        raise UserError(f"unknown --method {args.method!r}: use one of {', '.join(METHODS)}")
    with Outputs(inputs=[args.input, args.board]) as outputs:
        part = outputs.add("-o", args.output, "ranges.json")  # checked before the decode
        board = load_board(args.board) if args.board else None
        with progress_bar(f"decoding {args.input.name}", quiet=args.quiet) as progress:
            result = decode_file(args.input, progress=progress, board=board)
        cal = calibrate_range(result, method=args.method)
        cal.source["recording"] = args.input.name
        part.write_text(json.dumps(cal.to_dict(), indent=2) + "\n")
    if not args.quiet:
        print(f"range calibration ({cal.method}) from {len(result)} frames:", file=sys.stderr)
        for i, s in enumerate(cal.sensors):
            print(
                f"  sensor {i + 1}: | |a| - 1 | mean {s.residual_mean_g:.4f} g, "
                f"max {s.residual_max_g:.4f} g; {s.coverage:.0%} of orientations; "
                f"{s.still_samples} still frames",
                file=sys.stderr,
            )
    return 0
