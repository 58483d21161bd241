"""Resumable uploads: the tus 1.0.0 core protocol with the creation, creation-with-upload,
creation-defer-length and termination extensions (https://tus.io/protocols/resumable-upload).

A standard client (tus-js-client, Uppy) resumes after a dropped connection: HEAD tells it the
offset, PATCH appends from there. Live capture uses the same endpoint with a deferred length.
When the last byte arrives the file is checked and becomes a recording; the PATCH that
completes it answers ``Accmocap-Recording-Id`` (and GET /api/uploads/{id} tells it later).

The bytes on disk are the truth: a PATCH first trims the file to the offset the database
holds (a crash may have left bytes it never acknowledged), and an exclusive lock on the file
keeps two PATCHes of one upload apart (the second gets 423 Locked, which tus clients retry).
"""

from __future__ import annotations

import base64
import binascii
import fcntl
import logging
import os
from typing import Annotated

from fastapi import APIRouter, Header, Request, Response
from fastapi.concurrency import run_in_threadpool
from sqlalchemy.orm import Session

from accmocap.api.body_stream import BodyTooLarge, stream_body_to
from accmocap.api.deps import BlobsDep, DbDep, SessionsDep, SettingsDep
from accmocap.api.errors import ApiError
from accmocap.api.ingest import ingest, parse_sensor_list
from accmocap.api.models import ErrorBody, UploadPublic
from accmocap.errors import UserError
from accmocap.storage.blobs import LocalBlobStore, upload_key
from accmocap.storage.models import Upload, looks_like_id

log = logging.getLogger("accmocap.api")
router = APIRouter(prefix="/uploads", tags=["uploads"])

TUS_VERSION = "1.0.0"
TUS_EXTENSIONS = "creation,creation-with-upload,creation-defer-length,termination"
OFFSET_TYPE = "application/offset+octet-stream"
MAX_METADATA_CHARS = 4096
RESPONSES = {
    400: {"model": ErrorBody, "description": "a tus header is missing or malformed"},
    404: {"model": ErrorBody, "description": "no such upload"},
    409: {"model": ErrorBody, "description": "Upload-Offset does not match the server's"},
    412: {"model": ErrorBody, "description": "Tus-Resumable is not 1.0.0"},
    413: {"model": ErrorBody, "description": "larger than the upload limit"},
    415: {"model": ErrorBody, "description": "PATCH body is not application/offset+octet-stream"},
    422: {"model": ErrorBody, "description": "the finished file is not a stereo sound file"},
    423: {"model": ErrorBody, "description": "another request is writing this upload"},
}
TusResumable = Annotated[str | None, Header(alias="Tus-Resumable")]


def _tus_headers(settings, **extra: str) -> dict[str, str]:
    headers = {"Tus-Resumable": TUS_VERSION, "Cache-Control": "no-store"}
    headers.update(extra)
    return headers


def _require_tus(version: str | None) -> None:
    if version != TUS_VERSION:
        raise ApiError(
            412,
            f"Tus-Resumable is {version or 'missing'!r}: this server speaks tus {TUS_VERSION}",
            {"Tus-Version": TUS_VERSION, "Tus-Resumable": TUS_VERSION},
        )


def _parse_int(name: str, raw: str | None, *, required: bool) -> int | None:
    if raw is None:
        if required:
            raise ApiError(400, f"the {name} header is missing", {"Tus-Resumable": TUS_VERSION})
        return None
    if not raw.isdigit() or len(raw) > 19:
        raise ApiError(
            400,
            f"the {name} header must be a non-negative integer, not {raw[:40]!r}",
            {"Tus-Resumable": TUS_VERSION},
        )
    return int(raw)


def parse_metadata(raw: str | None) -> dict[str, str]:
    """``Upload-Metadata: filename d29yZC53YXY=,sensors QTEsQjI=`` -> {key: decoded text}."""
    if not raw:
        return {}
    if len(raw) > MAX_METADATA_CHARS:
        raise ApiError(400, "the Upload-Metadata header is too long (4096 characters at most)")
    out: dict[str, str] = {}
    for pair in raw.split(","):
        bits = pair.strip().split(" ")
        if not bits[0] or len(bits) > 2:
            raise ApiError(400, "Upload-Metadata must be 'key base64value' pairs, comma-separated")
        value = ""
        if len(bits) == 2:
            try:
                value = base64.b64decode(bits[1], validate=True).decode("utf-8")
            except (binascii.Error, UnicodeDecodeError):
                raise ApiError(
                    400, f"Upload-Metadata: the value of {bits[0][:40]!r} is not base64 UTF-8"
                ) from None
        if any(ord(c) < 32 or ord(c) == 127 for c in bits[0] + value):
            raise ApiError(400, "Upload-Metadata: control characters (such as NUL) are not allowed")
        out[bits[0]] = value
    return out


def _get_upload(db: Session, upload_id: str) -> Upload:
    up = db.get(Upload, upload_id) if looks_like_id(upload_id) else None
    if up is None:
        raise ApiError(
            404,
            f"no upload {upload_id[:64]!r}: it finished, was terminated, or never existed",
            {"Tus-Resumable": TUS_VERSION},
        )
    return up


@router.options("", status_code=204, responses={204: {"description": "tus capabilities"}})
@router.options("/{upload_id}", status_code=204, include_in_schema=False)
def tus_options(settings: SettingsDep, upload_id: str | None = None) -> Response:
    """tus discovery: versions, extensions and the largest upload this server takes."""
    return Response(
        status_code=204,
        headers={
            "Tus-Resumable": TUS_VERSION,
            "Tus-Version": TUS_VERSION,
            "Tus-Extension": TUS_EXTENSIONS,
            "Tus-Max-Size": str(settings.max_upload_bytes),
        },
    )


async def _write_body(
    request: Request, blobs: LocalBlobStore, up_id: str, offset: int, limit: int
) -> tuple[int, bool]:
    """Append the request body at ``offset`` under an exclusive lock; (new offset, cut)."""
    key = upload_key(up_id)
    with blobs.open_append(key) as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ApiError(
                423,
                "another request is writing this upload: retry in a moment",
                {"Tus-Resumable": TUS_VERSION},
            ) from None
        size = os.fstat(fh.fileno()).st_size
        if size > offset:  # bytes of an interrupted write we never acknowledged
            fh.truncate(offset)
        elif size < offset:
            # acknowledged bytes lost in a power cut (writes are not fsynced, for speed):
            # the file is the truth; the client asks HEAD and resends from there
            raise _ShorterOnDisk(size)
        try:
            written, cut = await stream_body_to(request, fh, limit - offset)
        except BodyTooLarge:
            fh.truncate(offset)
            raise
        return offset + written, cut


class _ShorterOnDisk(Exception):
    def __init__(self, size: int) -> None:
        self.size = size


def _finish(sessions, blobs: LocalBlobStore, up_id: str, new_offset: int) -> Upload:
    """Record the new offset; when complete, turn the file into a recording."""
    with sessions() as db:
        up = _get_upload(db, up_id)
        up.offset = new_offset
        db.commit()
        if up.length is None or new_offset < up.length:
            return up
        meta = up.upload_metadata or {}
        try:
            sensors = parse_sensor_list(meta.get("sensors"))
            rec = ingest(
                db,
                blobs,
                upload_key(up.id),
                name=meta.get("name") or meta.get("filename") or "",
                sensors=sensors,
            )
        except (UserError, ApiError) as exc:
            db.rollback()
            up = _get_upload(db, up_id)
            up.status, up.error = "failed", str(getattr(exc, "detail", exc))
            db.commit()
            blobs.delete(upload_key(up.id))
            return up
        up.status, up.recording_id = "complete", rec.id
        db.commit()
        return up


def _patch_response(settings, up: Upload) -> Response:
    headers = _tus_headers(settings, **{"Upload-Offset": str(up.offset)})
    if up.status == "failed":
        raise ApiError(422, up.error or "the upload could not be used", headers)
    if up.recording_id:
        headers["Accmocap-Recording-Id"] = up.recording_id
        headers["Access-Control-Expose-Headers"] = "Accmocap-Recording-Id, Upload-Offset"
    return Response(status_code=204, headers=headers)


@router.post(
    "",
    status_code=201,
    responses={**RESPONSES, 201: {"description": "created; Location names the upload"}},
    openapi_extra={
        "requestBody": {
            "required": False,
            "content": {OFFSET_TYPE: {"schema": {"type": "string", "format": "binary"}}},
        },
    },
)
async def create_upload(
    request: Request,
    settings: SettingsDep,
    sessions: SessionsDep,
    blobs: BlobsDep,
    tus_resumable: TusResumable = None,
    upload_length: Annotated[str | None, Header(alias="Upload-Length")] = None,
    upload_defer_length: Annotated[str | None, Header(alias="Upload-Defer-Length")] = None,
    upload_metadata: Annotated[str | None, Header(alias="Upload-Metadata")] = None,
) -> Response:
    """tus creation (with upload): Upload-Length, or Upload-Defer-Length: 1 for live capture.

    Metadata keys read: ``filename`` or ``name``, and ``sensors`` (serials at s1..s5,
    comma-separated)."""
    _require_tus(tus_resumable)
    length = _parse_int("Upload-Length", upload_length, required=False)
    if length is None:
        if upload_defer_length != "1":
            raise ApiError(
                400,
                "send Upload-Length (bytes), or Upload-Defer-Length: 1 when unknown",
                {"Tus-Resumable": TUS_VERSION},
            )
    elif length > settings.max_upload_bytes:
        raise BodyTooLarge(settings.max_upload_bytes)
    meta = parse_metadata(upload_metadata)
    if "sensors" in meta:
        parse_sensor_list(meta["sensors"])  # refuse a bad map now, not after an hour's upload

    def _create() -> Upload:
        with sessions() as db:
            up = Upload(length=length, offset=0, upload_metadata=meta)
            db.add(up)
            db.commit()
            return up

    up = await run_in_threadpool(_create)
    blobs.open_append(upload_key(up.id)).close()
    headers = _tus_headers(settings, Location=f"/api/uploads/{up.id}")
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype == OFFSET_TYPE:
        limit = length if length is not None else settings.max_upload_bytes
        new_offset, _cut = await _write_body(request, blobs, up.id, 0, limit)
        up = await run_in_threadpool(_finish, sessions, blobs, up.id, new_offset)
        if up.status == "failed":
            raise ApiError(422, up.error or "the upload could not be used", headers)
        headers["Upload-Offset"] = str(up.offset)
        if up.recording_id:
            headers["Accmocap-Recording-Id"] = up.recording_id
    elif length == 0:
        up = await run_in_threadpool(_finish, sessions, blobs, up.id, 0)
        if up.status == "failed":
            raise ApiError(422, up.error or "the upload could not be used", headers)
    return Response(status_code=201, headers=headers)


@router.head("/{upload_id}", responses={200: {"description": "Upload-Offset, Upload-Length"}})
def upload_offset(
    upload_id: str, settings: SettingsDep, db: DbDep, tus_resumable: TusResumable = None
) -> Response:
    """tus: how many bytes the server has (resume from Upload-Offset)."""
    _require_tus(tus_resumable)
    up = _get_upload(db, upload_id)
    headers = _tus_headers(settings, **{"Upload-Offset": str(up.offset)})
    if up.length is None:
        headers["Upload-Defer-Length"] = "1"
    else:
        headers["Upload-Length"] = str(up.length)
    if up.upload_metadata:
        headers["Upload-Metadata"] = ",".join(
            f"{k} {base64.b64encode(v.encode()).decode()}" if v else k
            for k, v in up.upload_metadata.items()
        )
    if up.recording_id:
        headers["Accmocap-Recording-Id"] = up.recording_id
    return Response(status_code=200, headers=headers)


@router.patch(
    "/{upload_id}",
    status_code=204,
    responses={**RESPONSES, 204: {"description": "appended; Upload-Offset is the new offset"}},
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {OFFSET_TYPE: {"schema": {"type": "string", "format": "binary"}}},
        },
    },
)
async def append_upload(
    upload_id: str,
    request: Request,
    settings: SettingsDep,
    sessions: SessionsDep,
    blobs: BlobsDep,
    tus_resumable: TusResumable = None,
    upload_offset: Annotated[str | None, Header(alias="Upload-Offset")] = None,
    upload_length: Annotated[str | None, Header(alias="Upload-Length")] = None,
) -> Response:
    """tus: append the body at Upload-Offset (409 when it is not the server's offset)."""
    _require_tus(tus_resumable)
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != OFFSET_TYPE:
        raise ApiError(
            415,
            f"a PATCH body must be Content-Type: {OFFSET_TYPE}",
            {"Tus-Resumable": TUS_VERSION},
        )
    offset = _parse_int("Upload-Offset", upload_offset, required=True)
    length = _parse_int("Upload-Length", upload_length, required=False)

    def _load() -> Upload:
        with sessions() as db:
            up = _get_upload(db, upload_id)
            if up.status == "failed":
                raise ApiError(
                    422, up.error or "the upload could not be used", {"Tus-Resumable": TUS_VERSION}
                )
            if length is not None:
                if up.length is not None and length != up.length:
                    raise ApiError(400, "Upload-Length cannot change once it is set")
                if length > settings.max_upload_bytes:
                    raise BodyTooLarge(settings.max_upload_bytes)
                if length < up.offset:
                    raise ApiError(400, "Upload-Length is less than the bytes already uploaded")
                up.length = length
                db.commit()
            if offset != up.offset:
                raise ApiError(
                    409,
                    f"Upload-Offset is {offset}, the server has {up.offset} bytes: "
                    "ask with HEAD and resume from there",
                    {"Tus-Resumable": TUS_VERSION, "Upload-Offset": str(up.offset)},
                )
            return up

    up = await run_in_threadpool(_load)
    if up.status == "complete":
        return _patch_response(settings, up)
    limit = up.length if up.length is not None else settings.max_upload_bytes
    try:
        new_offset, cut = await _write_body(request, blobs, up.id, offset, limit)
    except _ShorterOnDisk as short:
        await run_in_threadpool(_finish, sessions, blobs, up.id, short.size)
        raise ApiError(
            409,
            f"the server kept only {short.size} bytes of this upload: resume from there",
            {"Tus-Resumable": TUS_VERSION, "Upload-Offset": str(short.size)},
        ) from None
    up = await run_in_threadpool(_finish, sessions, blobs, up.id, new_offset)
    if cut:
        log.info("upload %s: connection dropped at %d bytes", up.id, new_offset)
    return _patch_response(settings, up)


@router.delete("/{upload_id}", status_code=204, responses=RESPONSES)
def terminate_upload(
    upload_id: str, db: DbDep, blobs: BlobsDep, tus_resumable: TusResumable = None
) -> Response:
    """tus termination: forget an unfinished upload and its bytes."""
    _require_tus(tus_resumable)
    up = _get_upload(db, upload_id)
    db.delete(up)
    db.commit()
    blobs.delete(upload_key(upload_id))
    return Response(status_code=204, headers={"Tus-Resumable": TUS_VERSION})


@router.get("/{upload_id}", response_model=UploadPublic, responses=RESPONSES)
def read_upload(upload_id: str, db: DbDep) -> UploadPublic:
    """Not tus: an upload's state, and the recording it became once complete."""
    up = _get_upload(db, upload_id)
    return UploadPublic(
        id=up.id,
        offset=up.offset,
        length=up.length,
        status=up.status,
        error=up.error,
        recording_id=up.recording_id,
    )
