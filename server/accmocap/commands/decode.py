"""`accmocap decode IN.wav -o frames.csv [--range ranges.json] [--board board.json]
[--report report.json]`."""

from __future__ import annotations

import argparse
import json
import queue
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Self

from accmocap.commands.progress import progress_bar

if TYPE_CHECKING:
    import numpy as np

    from accmocap.decode.analysis import Analysis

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
    # the decoder pulls in numpy: imported here, not when `accmocap --help` runs
    from accmocap.commands.outputs import Outputs
    from accmocap.commands.ranges import load_ranges
    from accmocap.decode.result import FramesCsvWriter
    from accmocap.decode.stream import decode_stream

    with Outputs(inputs=[args.input, args.range_file, args.board]) as outputs:
        # every output checked (and its temporary file made) before a second of decoding
        frames_part = outputs.add("-o", args.output, "frames.csv")
        report_part = outputs.add("--report", args.report, "report.json")
        ranges = load_ranges(args.range_file) if args.range_file else None
        board = None
        if args.board:  # pydantic's import (0.1 s) only for a profile
            from accmocap.board_profile import load_board

            board = load_board(args.board)

        def check(analysis: Analysis) -> None:  # before any frame: a calibration of the other
            if ranges is not None:  # polarity
                ranges.check_polarity(analysis.to_report()["data_polarity"], str(args.range_file))

        # frames.csv is written as the frames come, by a thread of its own: nothing of the take
        # is held in memory, and the formatting overlaps the decoding; it (and the report) are
        # renamed into place only when the whole take decoded
        with (
            open(frames_part, "wb", buffering=1 << 20) as fh,  # written a megabyte at a time
            _Background(FramesCsvWriter(fh).write) as write,
        ):

            def sink(t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> None:
                write(t_s, ranges.apply(values) if ranges is not None else values, flags)

            with progress_bar(f"decoding {args.input.name}", quiet=args.quiet) as progress:
                report = decode_stream(args.input, sink, progress, board, on_analysis=check)
        if ranges is not None:
            report["units"] = "g"
            report["range_calibration"] = str(args.range_file)
        else:
            report["units"] = "full scale (DC-restored level minus reference)"
        if report_part is not None:
            report_part.write_text(json.dumps(report, indent=2) + "\n")
    if not args.quiet:
        r = report
        c = r["coupling"]
        coupling = (
            "DC coupled" if c["order"] == 0 else f"{c['corner_hz']:.1f} Hz, order {c['order']}"
        )
        print(
            f"{r['frames']} frames from {r['duration_s']:.1f} s at {r['sample_rate_hz'] / 1000:g} kHz; "
            f"cycle {r['cycle_hz']:.2f} Hz; coupling {coupling}; "
            f"{len(r['gaps'])} gaps; {r['clipped_frames']} clipped frames"
            + ("; the file was cut short" if r.get("truncated") else ""),
            file=sys.stderr,
        )
        for note in r["notes"]:
            print(f"  note: {note}", file=sys.stderr)
    return 0


class _Background:
    """Calls ``fn`` on a thread of its own, in order, a few calls ahead at most; an error there
    is raised here (at the next call, or on leaving the ``with``)."""

    def __init__(self, fn: Callable[..., None], depth: int = 4) -> None:
        self.fn = fn
        self.calls: queue.Queue = queue.Queue(maxsize=depth)
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, name="frames-csv", daemon=True)

    def _run(self) -> None:
        while (call := self.calls.get()) is not None:
            if self.error is None:
                try:
                    self.fn(*call)
                except BaseException as exc:  # noqa: BLE001 - raised in the caller's thread
                    self.error = exc

    def __call__(self, *args: Any) -> None:
        if self.error is not None:
            raise self.error
        self.calls.put(args)

    def __enter__(self) -> Self:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.calls.put(None)
        self.thread.join()
        if self.error is not None and exc[0] is None:
            raise self.error
