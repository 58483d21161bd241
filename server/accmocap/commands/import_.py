"""`accmocap import ANIMATION.bvh|.glb [--session SESSION.json] [-o SESSION.json] [--export
OUT.bvh|.glb|.csv] [--up auto|y|z]`: read a keyframed animation as a clip, say what it holds
and how its joints map onto the session's bones; optionally add its description to the session
document and export it on the session's skeleton (through the same writers as a take)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HELP = "import a keyframed animation (BVH, glTF/GLB) as a clip of a session, or check one"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("animation", type=Path, help="the BVH, GLB or glTF file")
    p.add_argument("--session", type=Path, help="the session document its joints map onto")
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        help="write the session document with the clip added (may be --session)",
    )
    p.add_argument("--export", type=Path, help="also export the clip: .bvh, .glb or .csv")
    p.add_argument("--fps", type=float, default=None, help="export rate (default: the clip's)")
    p.add_argument("--up", default="auto", help="a BVH's up axis: auto (default), y or z")


def run(args: argparse.Namespace) -> int:
    from accmocap.clips import clip_description, read_clip
    from accmocap.commands.export import load_document
    from accmocap.commands.outputs import Outputs
    from accmocap.errors import UserError
    from accmocap.export import FORMATS, write_export
    from accmocap.storage.models import new_id

    if args.export and not args.session:
        raise UserError("--export needs --session: the clip plays on a session's rig")
    if args.output and not args.session:
        raise UserError("-o needs --session: the clip is added to that session's document")
    out_fmt = args.export.suffix.lower().lstrip(".") if args.export else None
    if args.export and out_fmt not in FORMATS:
        raise UserError(f"{args.export}: name the export .bvh, .glb or .csv")
    # -o may be the --session it reads (the clip added in place); no other output an input
    with Outputs(inputs=[args.animation, args.session]) as outputs:
        export_part = outputs.add("--export", args.export, "clip.bvh")
        doc_part = outputs.add("-o", args.output, "session.json", may_replace=args.session)
        try:
            data = args.animation.read_bytes()
        except OSError as exc:
            raise UserError(f"cannot read {args.animation}: {exc.strerror}") from None
        fmt, keys = read_clip(data, args.animation.name, args.up)
        doc = load_document(args.session) if args.session else {"rig": {"bones": []}}
        bones = [b["name"] for b in doc["rig"].get("bones") or []]
        clip = clip_description(new_id(), args.animation.name, fmt, keys, bones)
        print(
            f"{args.animation}: {fmt}, {keys.frames} frames at {keys.fps:g} fps "
            f"({keys.duration_s:.2f} s), {len(keys.joints)} joints",
            file=sys.stderr,
        )
        if args.session:
            for joint, bone in clip["bone_map"].items():
                print(f"  {joint} -> {bone}", file=sys.stderr)
            unmapped = [b for b in bones if b not in clip["bone_map"].values()]
            if unmapped:
                print(f"  not driven (rest pose): {', '.join(unmapped)}", file=sys.stderr)
        if export_part is not None:
            from accmocap.clips.mapping import clip_source
            from accmocap.export.pose import export_frames

            source = clip_source(doc, clip, keys)
            frames = export_frames(source, args.fps or keys.fps)
            write_export(export_part, out_fmt, source, frames)
        if doc_part is not None:
            doc["clips"] = [*(doc.get("clips") or []), clip]
            doc_part.write_text(json.dumps(doc, indent=1) + "\n")
    return 0
