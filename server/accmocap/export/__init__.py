"""Motion out: a session's solved take (or an imported clip) as BVH, glTF binary or CSV, on the
humanoid skeleton animation packages recognise (skeleton.py). One pose pipeline (pose.py) feeds
every format; `write_export` writes one atomically (a failure leaves no file behind)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from accmocap.errors import UserError
from accmocap.export.pose import ExportFrames, PoseSource

FORMATS = {"bvh": "text/plain", "glb": "model/gltf-binary", "csv": "text/csv"}


def write_export(
    path: str | Path, fmt: str, source: PoseSource, frames: ExportFrames, units: str = "m"
) -> int:
    """Writes `fmt` (bvh, glb, csv) to `path` through a temporary file in the same folder,
    renamed into place only when complete; returns the number of frames."""
    from accmocap.export.bvh import write_bvh
    from accmocap.export.csv import write_csv
    from accmocap.export.gltf import write_glb

    if fmt not in FORMATS:
        raise UserError(f"the export format must be one of {', '.join(FORMATS)}, not {fmt!r}")
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent or ".")
    try:
        if fmt == "glb":
            with os.fdopen(fd, "wb") as fh:
                count = write_glb(fh, source, frames)
        else:
            with os.fdopen(fd, "w", newline="\n", encoding="ascii") as fh:
                writer = write_bvh if fmt == "bvh" else write_csv
                count = writer(fh, source, frames, units)
        os.chmod(tmp, 0o644)  # mkstemp makes it 0600; an export is a file like any other
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return count
