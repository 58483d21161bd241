"""A session's take (or imported clip) as a file: ``GET /api/s/{token}/export.{bvh|glb|csv}``.

A retimed clip (a time map, or a retiming's pairs: accmocap.clips.timemap) is written on the
take's clock: as many frames as the retimed span holds at the rate asked for, each the clip's
pose at warp(t); ``start``/``end`` are then seconds from the span's start.

View links may export. The take is one of the session's recordings (default: the session's
take); its frames are range-calibrated and solved exactly as the session page shows them
(accmocap.export.pose). The file is written to a temporary file first, so a failure answers an
error, never half a file.
"""

from __future__ import annotations

import os
import re
import tempfile
from typing import Annotated, Literal

from fastapi import APIRouter, Query
from fastapi.responses import FileResponse
from starlette.background import BackgroundTask

from accmocap.api import queries
from accmocap.api.calibrated import calibrate_values
from accmocap.api.deps import SHARED_HEADERS, BlobsDep, ReadDbDep, ReadViewLink
from accmocap.api.errors import ApiError
from accmocap.api.models import ErrorBody
from accmocap.api.routes.sessions import NOT_FOUND
from accmocap.api.session_data import clip_entry, load_keys, played_take, stored_document
from accmocap.export import FORMATS
from accmocap.storage.blobs import frames_npz_key
from accmocap.storage.frames import load_frames_npz

router = APIRouter(tags=["export"])
MEDIA = FORMATS  # format -> media type


def _filename(doc: dict, what: str, fmt: str) -> str:
    def clean(text: str) -> str:
        return re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-.")[:80]

    return f"{clean(doc.get('name') or '') or 'session'}-{clean(what) or 'take'}.{fmt}"


@router.get(
    "/s/{token}/export.{fmt}",
    response_class=FileResponse,
    responses={
        200: {
            "content": {
                m: {"schema": {"type": "string", "format": "binary"}} for m in MEDIA.values()
            },
            "description": "the file (BVH text, glTF binary, or CSV)",
        },
        404: NOT_FOUND,
        409: {"model": ErrorBody, "description": "the take is not decoded or calibrated yet"},
        422: {"model": ErrorBody, "description": "the range, rate, units or rig cannot be used"},
    },
)
def export_take(
    token: str,
    fmt: Literal["bvh", "glb", "csv"],
    linked: ReadViewLink,
    db: ReadDbDep,
    blobs: BlobsDep,
    take: Annotated[
        str | None, Query(description="recording id (default: the session's take)")
    ] = None,
    clip: Annotated[
        str | None, Query(description="an imported clip's id, instead of a take")
    ] = None,
    fps: Annotated[float, Query(ge=1, le=1000, description="frames per second")] = 60.0,
    units: Annotated[Literal["m", "cm"], Query(description="BVH and CSV positions")] = "m",
    start: Annotated[float | None, Query(description="s from the take's start")] = None,
    end: Annotated[float | None, Query(description="s from the take's start")] = None,
) -> FileResponse:
    """The solved take at a uniform rate on the humanoid skeleton (Hips, Spine, ... names)."""
    from accmocap.export import write_export
    from accmocap.export.pose import export_frames, take_source

    s = linked.session
    doc = stored_document(s)
    if clip is not None:
        from accmocap.clips.mapping import clip_source
        from accmocap.clips.timemap import dtw_pending, retiming_of

        entry = clip_entry(doc, clip)
        span = None
        retiming = retiming_of(doc, clip)
        if dtw_pending(doc, entry):  # exporting now would give the page's stand-in timing
            raise ApiError(
                409,
                "this clip's dtw alignment has not been saved yet: open the session page, let "
                "'Aligning with dtw…' finish (it saves by itself), then export again; or choose "
                "the linear or smooth method",
                SHARED_HEADERS,
            )
        if not entry.get("time_map") and retiming is not None:
            # pairs but no time map yet: the warp's ends are the retimed take's first and last frame
            rec = queries.session_recording(db, s, str(retiming["take"]))
            queries.require_done(db, rec, f"/api/s/{token}/recordings/{rec.id}/events")
            t_take, _, _ = load_frames_npz(blobs.local_path(frames_npz_key(rec.id)))
            span = (float(t_take[0]), float(t_take[-1]))
        source = clip_source(doc, entry, load_keys(blobs, s.id, clip), span)
        what = entry.get("name") or clip
    else:
        recordings = [t["recording_id"] for t in doc["takes"]]
        rec_id = take or played_take(doc)
        if rec_id is None:
            raise ApiError(
                409, "this session has no take yet: add a recording to it first", SHARED_HEADERS
            )
        if rec_id not in recordings:
            raise ApiError(
                404, f"recording {rec_id[:64]!r} is not one of this session's takes", SHARED_HEADERS
            )
        rec = queries.session_recording(db, s, rec_id)
        queries.require_done(db, rec, f"/api/s/{token}/recordings/{rec.id}/events")
        t_s, values, _ = load_frames_npz(blobs.local_path(frames_npz_key(rec.id)))
        source = take_source(doc, t_s, calibrate_values(db, rec, values))
        what = re.sub(r"\.wav$", "", rec.name or rec.id, flags=re.IGNORECASE)
    frames = export_frames(source, fps, start, end)
    fd, tmp = tempfile.mkstemp(suffix=f".{fmt}")
    os.close(fd)
    try:
        write_export(tmp, fmt, source, frames, units)
    except BaseException:
        os.unlink(tmp)
        raise
    return FileResponse(
        tmp,
        media_type=MEDIA[fmt],
        filename=_filename(doc, what, fmt),
        headers=dict(SHARED_HEADERS),
        background=BackgroundTask(os.unlink, tmp),
    )
