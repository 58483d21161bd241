"""`accmocap export SESSION.json FRAMES.csv -o take.bvh|take.glb|take.csv [--fps 60]
[--units m|cm] [--start S] [--end S]`: a session's take as BVH, GLB or CSV, solved as the
session page shows it (accmocap.export.pose)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

HELP = "export a session's take (its frames in g) as BVH, glTF binary (GLB) or CSV"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("session", type=Path, help="the session document (JSON, as GET /api/s/<link>)")
    p.add_argument(
        "frames", type=Path, help="the take's frames in g (frames.csv of `accmocap decode --range`)"
    )
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        help="the file to write: .bvh, .glb or .csv (the format follows the suffix)",
    )
    p.add_argument("--fps", type=float, default=60.0, help="frames per second (default 60)")
    p.add_argument("--units", default="m", help="m (default) or cm, for BVH and CSV")
    p.add_argument("--start", type=float, default=None, help="seconds from the take's start")
    p.add_argument("--end", type=float, default=None, help="seconds from the take's start")


def load_document(path: Path) -> dict:
    from accmocap.errors import UserError

    try:
        data = json.loads(path.read_text())
    except OSError as exc:
        raise UserError(f"cannot read the session {path}: {exc.strerror}") from None
    except (ValueError, UnicodeDecodeError):
        raise UserError(f"{path} is not JSON: save the session with GET /api/s/<link>") from None
    if isinstance(data, dict) and isinstance(data.get("document"), dict):
        data = data["document"]  # the API's answer, not just the document
    if not isinstance(data, dict) or not isinstance(data.get("rig"), dict):
        raise UserError(f"{path} has no rig: it is not a session document")
    from pydantic import ValidationError

    from accmocap.session.document import SessionDocument

    try:  # an older document is upgraded, as the server does
        return SessionDocument.model_validate(data).model_dump(mode="json")
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise UserError(f"{path}: {where}: {first['msg']}") from None


def load_frames(path: Path) -> tuple[np.ndarray, np.ndarray]:
    import numpy as np

    from accmocap.errors import UserError

    try:
        with open(path) as fh:
            header = fh.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except OSError as exc:
        raise UserError(f"cannot read the frames {path}: {exc.strerror}") from None
    except ValueError:
        raise UserError(f"{path} is not a frames.csv (t, s1x ... s5z, flags)") from None
    if header[:1] != ["t"] or data.shape[1] < 16:
        raise UserError(f"{path} is not a frames.csv (t, s1x ... s5z, flags)")
    return data[:, 0], data[:, 1:16]


def run(args: argparse.Namespace) -> int:
    from accmocap.commands.outputs import Outputs
    from accmocap.errors import UserError
    from accmocap.export import FORMATS, write_export
    from accmocap.export.pose import export_frames, take_source

    fmt = args.output.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise UserError(f"{args.output}: name the output .bvh, .glb or .csv")
    with Outputs(inputs=[args.session, args.frames]) as outputs:
        part = outputs.add("-o", args.output, f"take.{fmt}")  # checked before the solve
        doc = load_document(args.session)
        t, values = load_frames(args.frames)
        source = take_source(doc, t, values)
        frames = export_frames(source, args.fps, args.start, args.end)
        count = write_export(part, fmt, source, frames, args.units)
    print(f"{args.output}: {count} frames at {args.fps:g} fps", file=sys.stderr)
    return 0
