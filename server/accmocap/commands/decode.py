"""`accmocap decode IN.wav -o frames.csv [--range ranges.json] [--board board.json]
[--report report.json]`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from accmocap.commands.progress import progress_bar
from accmocap.errors import UserError

HELP = "decode a stereo WAV from the board into frames.csv (one frame per cycle)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", type=Path, help="the recording (stereo WAV)")
    p.add_argument("-o", "--output", type=Path, required=True, help="frames.csv to write")
    p.add_argument(
        "--range",
        dest="range_file",
        type=Path,
        help="ranges.json from `accmocap calibrate-range`: values in g instead of full scale",
    )
    p.add_argument("--report", type=Path, help="write what the decoder found as JSON")
    p.add_argument(
        "--board",
        type=Path,
        help="the board's profile (shared/boards/*.json): tells the data polarity, and the start "
        "edge of a take too still to tell it",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def run(args: argparse.Namespace) -> int:
    # the decoder pulls in numpy and scipy: imported here, not when `accmocap --help` runs
    from accmocap.board_profile import load_board
    from accmocap.commands.ranges import load_ranges
    from accmocap.decode import decode_file

    ranges = load_ranges(args.range_file) if args.range_file else None
    board = load_board(args.board) if args.board else None
    if args.output.is_dir():
        raise UserError(f"{args.output} is a folder: give a file name such as frames.csv")
    with progress_bar(f"decoding {args.input.name}", quiet=args.quiet) as progress:
        result = decode_file(args.input, progress=progress, board=board)
    if ranges is not None:
        ranges.check_polarity(result.report["data_polarity"], str(args.range_file))
        result.values = ranges.apply(result.values)
        result.report["units"] = "g"
        result.report["range_calibration"] = str(args.range_file)
    else:
        result.report["units"] = "full scale (DC-restored level minus reference)"
    result.to_csv(args.output)
    if args.report:
        args.report.write_text(json.dumps(result.report, indent=2) + "\n")
    if not args.quiet:
        r = result.report
        c = r["coupling"]
        coupling = (
            "DC coupled" if c["order"] == 0 else f"{c['corner_hz']:.1f} Hz, order {c['order']}"
        )
        print(
            f"{len(result)} frames from {r['duration_s']:.1f} s at {r['sample_rate_hz'] / 1000:g} kHz; "
            f"cycle {r['cycle_hz']:.2f} Hz; coupling {coupling}; "
            f"{len(r['gaps'])} gaps; {r['clipped_frames']} clipped frames"
            + ("; the file was cut short" if r.get("truncated") else ""),
            file=sys.stderr,
        )
        for note in r["notes"]:
            print(f"  note: {note}", file=sys.stderr)
    return 0
