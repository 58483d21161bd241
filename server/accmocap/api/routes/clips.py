"""Imported clips of a session: ``POST /api/s/{token}/clips`` (edit links; the BVH or glTF/GLB
file as the raw body), ``GET`` and ``DELETE /api/s/{token}/clips/{clip_id}``.

The document's `clips` list describes each clip (accmocap.api.models.Clip); the keys are a blob
beside the session (accmocap.clips.keys.clip_key). Adding or removing a clip is a new version of
the document, as any edit is: the answer carries its ETag.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request, Response
from sqlalchemy import update
from sqlalchemy.orm import Session

from accmocap.api.deps import SHARED_HEADERS, BlobsDep, DbDep, EditLink, ReadViewLink
from accmocap.api.errors import ApiError
from accmocap.api.models import Clip, ClipCreated, ClipKeysPublic, ErrorBody, SessionDocument
from accmocap.api.routes.sessions import FORBIDDEN, NOT_FOUND, _etag
from accmocap.api.session_data import clip_entry, load_keys, stored_document
from accmocap.clips import MAX_CLIP_BYTES
from accmocap.clips.keys import clip_key
from accmocap.storage.models import SessionRow, new_id, utcnow

router = APIRouter(tags=["clips"])


def _save(db: Session, s: SessionRow, document: dict) -> int:
    document = SessionDocument.model_validate(document).model_dump(mode="json")
    result = db.execute(
        update(SessionRow)
        .where(SessionRow.id == s.id, SessionRow.version == s.version)
        .values(document=document, version=SessionRow.version + 1, updated_at=utcnow())
    )
    if result.rowcount != 1:
        db.rollback()
        raise ApiError(412, "another editor saved at the same moment: try again", SHARED_HEADERS)
    db.commit()
    db.refresh(s)
    return s.version


@router.post(
    "/s/{token}/clips",
    status_code=201,
    response_model=ClipCreated,
    responses={
        403: FORBIDDEN,
        404: NOT_FOUND,
        413: {"model": ErrorBody, "description": "the file is too large"},
        422: {"model": ErrorBody, "description": "not a BVH or glTF animation we can use"},
    },
    openapi_extra={
        "requestBody": {
            "required": True,
            "description": "The animation file itself: BVH text, or glTF 2.0 (.glb or .gltf).",
            "content": {
                "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
                "model/gltf-binary": {"schema": {"type": "string", "format": "binary"}},
            },
        }
    },
)
async def import_clip(
    request: Request,
    response: Response,
    linked: EditLink,
    db: DbDep,
    blobs: BlobsDep,
    name: Annotated[str, Query(max_length=255, description="the file's name")] = "",
    up: Annotated[str, Query(pattern="^(auto|y|z)$", description="BVH up axis")] = "auto",
) -> ClipCreated:
    """Import a keyframed animation; its joints are mapped to the session's bones by name."""
    from fastapi.concurrency import run_in_threadpool

    from accmocap.clips import clip_description, read_clip

    s = linked.session
    data = bytearray()
    async for part in request.stream():
        data += part
        if len(data) > MAX_CLIP_BYTES:
            raise ApiError(413, f"the file is over {MAX_CLIP_BYTES >> 20} MB", SHARED_HEADERS)
    if not data:
        raise ApiError(422, "the request has no file: send the BVH or GLB as the body")
    fmt, keys = await run_in_threadpool(read_clip, bytes(data), name, up)
    doc = stored_document(s)
    bones = [b.get("name", "") for b in (doc.get("rig") or {}).get("bones") or []]
    clip_id = new_id()
    entry = clip_description(clip_id, name or f"clip {clip_id[:8]}", fmt, keys, bones)
    with blobs.writing(clip_key(s.id, clip_id)) as tmp:
        tmp.write_bytes(keys.to_bytes())
    doc["clips"] = [*(doc.get("clips") or []), entry]
    try:
        version = _save(db, s, doc)
    except ApiError:
        blobs.delete(clip_key(s.id, clip_id))
        raise
    response.headers.update(SHARED_HEADERS)
    response.headers["ETag"] = _etag(version)
    return ClipCreated(clip=Clip.model_validate(entry), version=version)


@router.get("/s/{token}/clips/{clip_id}", response_model=ClipKeysPublic, responses={404: NOT_FOUND})
def read_clip_keys(
    clip_id: str, linked: ReadViewLink, blobs: BlobsDep, response: Response
) -> ClipKeysPublic:
    """The clip's keys, for playing it in the viewport."""
    s = linked.session
    entry = clip_entry(stored_document(s), clip_id)
    keys = load_keys(blobs, s.id, clip_id)
    response.headers.update(SHARED_HEADERS)
    return ClipKeysPublic(
        clip=Clip.model_validate(entry),
        parents=keys.parents,
        rest_dir_m=keys.rest_dir_m.round(6).tolist(),
        quat_xyzw=keys.quat_xyzw.reshape(-1).round(6).tolist(),
    )


@router.delete(
    "/s/{token}/clips/{clip_id}", status_code=204, responses={403: FORBIDDEN, 404: NOT_FOUND}
)
def delete_clip(clip_id: str, linked: EditLink, db: DbDep, blobs: BlobsDep) -> Response:
    """Remove the clip from the session (and its keys)."""
    s = linked.session
    doc = stored_document(s)
    clip_entry(doc, clip_id)
    doc["clips"] = [c for c in doc.get("clips") or [] if c.get("id") != clip_id]
    version = _save(db, s, doc)
    blobs.delete(clip_key(s.id, clip_id))
    return Response(status_code=204, headers={**SHARED_HEADERS, "ETag": _etag(version)})
