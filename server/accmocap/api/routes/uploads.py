"""Resumable uploads into a workspace: the tus 1.0.0 core protocol with the creation,
creation-with-upload, creation-defer-length and termination extensions
(https://tus.io/protocols/resumable-upload), under ``/api/w/{workspace_token}/uploads``, and
the same under ``/api/s/{token}/uploads`` for whoever holds a session's edit link: that upload
lands in the session's workspace (a view link is 403), so every holder of its links sees it.

A standard client (tus-js-client, Uppy) resumes after a dropped connection: HEAD tells it the
offset, PATCH appends from there. Live capture uses the same endpoint with a deferred length.
When the last byte arrives the file is checked and becomes a recording; the PATCH that
completes it answers ``Accmocap-Recording-Id`` (and GET .../uploads/{id} tells it later).

Crash consistency: an exclusive lock on the file keeps two PATCHes of one upload apart (the
second gets 423 Locked, which tus clients retry) and is held until the offset is committed.
While the body streams, the file is fsynced and then the offset committed every few MiB, so
the offset never counts a byte that is not on disk, and a killed PATCH resumes from the last
commit. A PATCH first trims the file to the committed offset (the bytes after it were never
acknowledged).
"""

from __future__ import annotations

import fcntl
import logging
import os
from typing import Annotated, BinaryIO

from fastapi import APIRouter, Header, Request, Response
from fastapi.concurrency import run_in_threadpool
from sqlalchemy.orm import Session, sessionmaker

from accmocap.api import queries, tus
from accmocap.api.body_stream import BodyTooLarge, make_durable, stream_body_to
from accmocap.api.deps import (
    SHARED_HEADERS,
    BlobsDep,
    DbDep,
    EditLinkWorkspace,
    ReadDbDep,
    SessionsDep,
    SettingsDep,
    Workspace,
)
from accmocap.api.errors import ApiError
from accmocap.api.ingest import check_board, ingest, parse_sensor_list
from accmocap.api.models import ErrorBody, UploadPublic
from accmocap.errors import UserError
from accmocap.settings import Settings
from accmocap.storage.blobs import LocalBlobStore, upload_key
from accmocap.storage.models import Upload, looks_like_id, utcnow

log = logging.getLogger("accmocap.api")
router = APIRouter(prefix="/w/{workspace_token}/uploads", tags=["uploads"])
# the same protocol through a session's edit link: the take lands in the session's workspace
# (whoever holds the edit link adds takes every holder of the session's links sees)
session_router = APIRouter(prefix="/s/{token}/uploads", tags=["sessions"])

RESPONSES: dict[int | str, dict] = {
    400: {"model": ErrorBody, "description": "a tus header is missing or malformed"},
    404: {"model": ErrorBody, "description": "no such upload in this workspace"},
    409: {"model": ErrorBody, "description": "Upload-Offset does not match the server's"},
    412: {"model": ErrorBody, "description": "Tus-Resumable is not 1.0.0"},
    413: {"model": ErrorBody, "description": "larger than the upload limit"},
    415: {"model": ErrorBody, "description": "PATCH body is not application/offset+octet-stream"},
    422: {"model": ErrorBody, "description": "the finished file is not a stereo sound file"},
    423: {"model": ErrorBody, "description": "another request is writing this upload"},
    429: {"model": ErrorBody, "description": "too many unfinished uploads in this workspace"},
    507: {"model": ErrorBody, "description": "a quota or the server's disk is full"},
}
SESSION_RESPONSES: dict[int | str, dict] = {
    **RESPONSES,
    403: {"model": ErrorBody, "description": "a view link cannot add takes"},
    404: {"model": ErrorBody, "description": "unknown or revoked link, or no such upload"},
}
TusResumable = Annotated[str | None, Header(alias="Tus-Resumable")]


def _get_upload(db: Session, workspace_id: str, upload_id: str) -> Upload:
    up = db.get(Upload, upload_id) if looks_like_id(upload_id) else None
    if up is None or up.workspace_id != workspace_id:
        raise tus.error(
            404, f"no upload {upload_id[:64]!r}: it finished, was terminated, or never existed"
        )
    return up


@router.options("", status_code=204, responses={204: {"description": "tus capabilities"}})
@router.options("/{upload_id}", status_code=204, include_in_schema=False)
@session_router.options("", status_code=204, responses={204: {"description": "tus capabilities"}})
@session_router.options("/{upload_id}", status_code=204, include_in_schema=False)
def tus_options(settings: SettingsDep, upload_id: str | None = None) -> Response:
    """tus discovery: versions, extensions and the largest upload this server takes."""
    return Response(
        status_code=204,
        headers={
            "Tus-Resumable": tus.TUS_VERSION,
            "Tus-Version": tus.TUS_VERSION,
            "Tus-Extension": tus.TUS_EXTENSIONS,
            "Tus-Max-Size": str(settings.max_upload_bytes),
        },
    )


class _ShorterOnDisk(Exception):
    def __init__(self, size: int) -> None:
        self.size = size


def _commit_offset(sessions: sessionmaker[Session], up_id: str, offset: int) -> None:
    with sessions() as db:
        up = db.get(Upload, up_id)
        if up is not None and up.status == "uploading":
            up.offset, up.updated_at = offset, utcnow()
            db.commit()


def _finish(
    sessions: sessionmaker[Session], blobs: LocalBlobStore, up_id: str, offset: int
) -> Upload:
    """Commit the new offset; when complete, turn the file into a recording."""
    with sessions() as db:
        up = db.get(Upload, up_id)
        if up is None:
            raise tus.error(404, "this upload was terminated while it was being written")
        up.offset, up.updated_at = offset, utcnow()
        db.commit()
        if up.length is None or offset < up.length:
            return up
        meta = up.upload_metadata or {}
        try:
            sensors = parse_sensor_list(meta.get("sensors"))
            board_id = check_board(db, up.workspace_id, meta.get("board"))
            rec = ingest(
                db,
                blobs,
                upload_key(up.id),
                workspace_id=up.workspace_id,
                name=meta.get("name") or meta.get("filename") or "",
                sensors=sensors,
                board_id=board_id,
            )
        except (UserError, ApiError) as exc:
            db.rollback()
            up = db.get(Upload, up_id)
            up.status, up.error = "failed", str(getattr(exc, "detail", exc))
            db.commit()
            blobs.delete(upload_key(up.id))
            return up
        up.status, up.recording_id = "complete", rec.id
        db.commit()
        return up


def _lock(fh: BinaryIO) -> None:
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise tus.error(423, "another request is writing this upload: retry in a moment") from None


async def _append(
    request: Request,
    settings: Settings,
    sessions: sessionmaker[Session],
    blobs: LocalBlobStore,
    workspace_id: str,
    up_id: str,
    offset: int,
) -> tuple[Upload, bool]:
    """Append the body at ``offset`` under the file's lock, held until the offset is
    committed (and the file, when complete, became a recording); (upload, cut short)."""
    key = upload_key(up_id)
    with blobs.open_append(key) as fh:
        _lock(fh)

        def _reload() -> Upload:
            with sessions() as db:
                return _get_upload(db, workspace_id, up_id)

        up = await run_in_threadpool(_reload)  # under the lock: no other PATCH moves it now
        if up.status != "uploading":
            if up.status == "complete" and os.fstat(fh.fileno()).st_size == 0:
                blobs.delete(key)  # our open_append made it again after the move
            return up, False
        if offset != up.offset:
            raise tus.error(
                409,
                f"Upload-Offset is {offset}, the server has {up.offset} bytes: "
                "ask with HEAD and resume from there",
                Upload_Offset=str(up.offset),
            )
        size = os.fstat(fh.fileno()).st_size
        if size > offset:  # bytes of an interrupted write we never acknowledged
            fh.truncate(offset)
        elif size < offset:  # acknowledged bytes lost (a disk that lied about fsync)
            raise _ShorterOnDisk(size)
        limit = up.length if up.length is not None else settings.max_upload_bytes

        async def _durable(written: int) -> None:
            await run_in_threadpool(_commit_offset, sessions, up_id, offset + written)

        try:
            written, cut = await stream_body_to(
                request,
                fh,
                limit - offset,
                on_durable=_durable,
                durable_every=settings.upload_commit_bytes,
            )
        except BodyTooLarge:
            fh.truncate(offset)
            raise
        make_durable(fh)
        up = await run_in_threadpool(_finish, sessions, blobs, up_id, offset + written)
        return up, cut


def _patch_response(up: Upload) -> Response:
    headers = tus.headers(Upload_Offset=str(up.offset))
    if up.status == "failed":
        raise ApiError(422, up.error or "the upload could not be used", headers)
    if up.recording_id:
        headers["Accmocap-Recording-Id"] = up.recording_id
        headers["Access-Control-Expose-Headers"] = "Accmocap-Recording-Id, Upload-Offset"
    return Response(status_code=204, headers=headers)


BODY_SCHEMA = {tus.OFFSET_TYPE: {"schema": {"type": "string", "format": "binary"}}}
CREATE_EXTRA = {"requestBody": {"required": False, "content": BODY_SCHEMA}}
PATCH_EXTRA = {"requestBody": {"required": True, "content": BODY_SCHEMA}}
CREATED = {201: {"description": "created; Location names the upload"}}
APPENDED = {204: {"description": "appended; Upload-Offset is the new offset"}}
OFFSET = {200: {"description": "Upload-Offset, Upload-Length"}}
UploadLength = Annotated[str | None, Header(alias="Upload-Length")]
UploadDeferLength = Annotated[str | None, Header(alias="Upload-Defer-Length")]
UploadMetadata = Annotated[str | None, Header(alias="Upload-Metadata")]
UploadOffset = Annotated[str | None, Header(alias="Upload-Offset")]


async def _create_upload(
    base: str,
    workspace_id: str,
    request: Request,
    settings: Settings,
    sessions: sessionmaker[Session],
    blobs: LocalBlobStore,
    tus_resumable: str | None,
    upload_length: str | None,
    upload_defer_length: str | None,
    upload_metadata: str | None,
    extra_headers: dict[str, str],
) -> Response:
    """tus creation into ``workspace_id``; ``base`` is the uploads path the Location is under."""
    tus.require_version(tus_resumable)
    length = tus.parse_int("Upload-Length", upload_length, required=False)
    if length is None:
        if upload_defer_length != "1":
            raise tus.error(
                400, "send Upload-Length (bytes), or Upload-Defer-Length: 1 when unknown"
            )
    elif length > settings.max_upload_bytes:
        raise BodyTooLarge(settings.max_upload_bytes)
    meta = tus.parse_metadata(upload_metadata)
    if "sensors" in meta:
        parse_sensor_list(meta["sensors"])  # refuse a bad map now, not after an hour's upload
    queries.check_disk(settings)

    def _create() -> Upload:
        with sessions() as db:
            check_board(db, workspace_id, meta.get("board"))  # refuse an unknown board now
            queries.check_upload_quota(db, settings, workspace_id, length or 0)
            up = Upload(workspace_id=workspace_id, length=length, offset=0, upload_metadata=meta)
            db.add(up)
            db.commit()
            return up

    up = await run_in_threadpool(_create)
    blobs.open_append(upload_key(up.id)).close()
    headers = {**extra_headers, **tus.headers(Location=f"{base}/{up.id}")}
    if tus.media_type(request) == tus.OFFSET_TYPE:
        up, _cut = await _append(request, settings, sessions, blobs, workspace_id, up.id, 0)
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


def _offset_response(
    db: Session, workspace_id: str, upload_id: str, tus_resumable: str | None
) -> Response:
    tus.require_version(tus_resumable)
    up = _get_upload(db, workspace_id, upload_id)
    headers = tus.headers(Upload_Offset=str(up.offset))
    if up.length is None:
        headers["Upload-Defer-Length"] = "1"
    else:
        headers["Upload-Length"] = str(up.length)
    if up.upload_metadata:
        headers["Upload-Metadata"] = tus.format_metadata(up.upload_metadata)
    if up.recording_id:
        headers["Accmocap-Recording-Id"] = up.recording_id
    return Response(status_code=200, headers=headers)


async def _append_upload(
    upload_id: str,
    workspace_id: str,
    request: Request,
    settings: Settings,
    sessions: sessionmaker[Session],
    blobs: LocalBlobStore,
    tus_resumable: str | None,
    upload_offset: str | None,
    upload_length: str | None,
) -> Response:
    tus.require_version(tus_resumable)
    if tus.media_type(request) != tus.OFFSET_TYPE:
        raise tus.error(415, f"a PATCH body must be Content-Type: {tus.OFFSET_TYPE}")
    offset = tus.parse_int("Upload-Offset", upload_offset, required=True)
    length = tus.parse_int("Upload-Length", upload_length, required=False)

    def _load() -> Upload:
        with sessions() as db:
            up = _get_upload(db, workspace_id, upload_id)
            if up.status == "failed":
                raise tus.error(422, up.error or "the upload could not be used")
            if length is not None:
                if up.length is not None and length != up.length:
                    raise tus.error(400, "Upload-Length cannot change once it is set")
                if length > settings.max_upload_bytes:
                    raise BodyTooLarge(settings.max_upload_bytes)
                if length < up.offset:
                    raise tus.error(400, "Upload-Length is less than the bytes already uploaded")
                up.length = length
                db.commit()
            if offset != up.offset:
                raise tus.error(
                    409,
                    f"Upload-Offset is {offset}, the server has {up.offset} bytes: "
                    "ask with HEAD and resume from there",
                    Upload_Offset=str(up.offset),
                )
            return up

    up = await run_in_threadpool(_load)
    if up.status == "complete":
        return _patch_response(up)
    try:
        up, cut = await _append(request, settings, sessions, blobs, workspace_id, up.id, offset)
    except _ShorterOnDisk as short:
        await run_in_threadpool(_finish, sessions, blobs, up.id, short.size)
        raise tus.error(
            409,
            f"the server kept only {short.size} bytes of this upload: resume from there",
            Upload_Offset=str(short.size),
        ) from None
    if cut:
        log.info("upload %s: connection dropped at %d bytes", up.id, up.offset)
    return _patch_response(up)


def _terminate(
    db: Session, blobs: LocalBlobStore, workspace_id: str, upload_id: str, tus_resumable: str | None
) -> Response:
    tus.require_version(tus_resumable)
    up = _get_upload(db, workspace_id, upload_id)
    db.delete(up)
    db.commit()
    blobs.delete(upload_key(upload_id))
    return Response(status_code=204, headers={"Tus-Resumable": tus.TUS_VERSION})


def _public(db: Session, workspace_id: str, upload_id: str) -> UploadPublic:
    up = _get_upload(db, workspace_id, upload_id)
    return UploadPublic(
        id=up.id,
        offset=up.offset,
        length=up.length,
        status=up.status,
        error=up.error,
        recording_id=up.recording_id,
    )


# -- /api/w/{workspace_token}/uploads ------------------------------------------------------
@router.post("", status_code=201, responses={**RESPONSES, **CREATED}, openapi_extra=CREATE_EXTRA)
async def create_upload(
    workspace_token: str,
    workspace: Workspace,
    request: Request,
    settings: SettingsDep,
    sessions: SessionsDep,
    blobs: BlobsDep,
    tus_resumable: TusResumable = None,
    upload_length: UploadLength = None,
    upload_defer_length: UploadDeferLength = None,
    upload_metadata: UploadMetadata = None,
) -> Response:
    """tus creation (with upload): Upload-Length, or Upload-Defer-Length: 1 for live capture.

    Metadata keys read: ``filename`` or ``name``, ``board`` (the id of the board it is recorded
    with: the recording knows its serials from it) and ``sensors`` (serials at s1..s5,
    comma-separated, overriding the board's)."""
    return await _create_upload(
        f"/api/w/{workspace_token}/uploads",
        workspace.id,
        request,
        settings,
        sessions,
        blobs,
        tus_resumable,
        upload_length,
        upload_defer_length,
        upload_metadata,
        {},
    )


@router.head("/{upload_id}", responses=OFFSET)
def upload_offset(
    upload_id: str, workspace: Workspace, db: ReadDbDep, tus_resumable: TusResumable = None
) -> Response:
    """tus: how many bytes the server has (resume from Upload-Offset)."""
    return _offset_response(db, workspace.id, upload_id, tus_resumable)


@router.patch(
    "/{upload_id}", status_code=204, responses={**RESPONSES, **APPENDED}, openapi_extra=PATCH_EXTRA
)
async def append_upload(
    upload_id: str,
    workspace: Workspace,
    request: Request,
    settings: SettingsDep,
    sessions: SessionsDep,
    blobs: BlobsDep,
    tus_resumable: TusResumable = None,
    upload_offset: UploadOffset = None,
    upload_length: UploadLength = None,
) -> Response:
    """tus: append the body at Upload-Offset (409 when it is not the server's offset)."""
    return await _append_upload(
        upload_id,
        workspace.id,
        request,
        settings,
        sessions,
        blobs,
        tus_resumable,
        upload_offset,
        upload_length,
    )


@router.delete("/{upload_id}", status_code=204, responses=RESPONSES)
def terminate_upload(
    upload_id: str,
    workspace: Workspace,
    db: DbDep,
    blobs: BlobsDep,
    tus_resumable: TusResumable = None,
) -> Response:
    """tus termination: forget an unfinished upload and its bytes."""
    return _terminate(db, blobs, workspace.id, upload_id, tus_resumable)


@router.get("/{upload_id}", response_model=UploadPublic, responses=RESPONSES)
def read_upload(upload_id: str, workspace: Workspace, db: ReadDbDep) -> UploadPublic:
    """Not tus: an upload's state, and the recording it became once complete."""
    return _public(db, workspace.id, upload_id)


# -- /api/s/{token}/uploads: the same through a session's edit link ------------------------
@session_router.post(
    "", status_code=201, responses={**SESSION_RESPONSES, **CREATED}, openapi_extra=CREATE_EXTRA
)
async def create_session_upload(
    token: str,
    workspace: EditLinkWorkspace,
    request: Request,
    settings: SettingsDep,
    sessions: SessionsDep,
    blobs: BlobsDep,
    tus_resumable: TusResumable = None,
    upload_length: UploadLength = None,
    upload_defer_length: UploadDeferLength = None,
    upload_metadata: UploadMetadata = None,
) -> Response:
    """tus creation through a session's edit link: the recording goes into the session's
    workspace (a view link is 403). Metadata as for a workspace's uploads; the take still has
    to be added to the session's document (PUT /api/s/{token})."""
    return await _create_upload(
        f"/api/s/{token}/uploads",
        workspace.id,
        request,
        settings,
        sessions,
        blobs,
        tus_resumable,
        upload_length,
        upload_defer_length,
        upload_metadata,
        SHARED_HEADERS,
    )


@session_router.head("/{upload_id}", responses=OFFSET)
def session_upload_offset(
    upload_id: str,
    workspace: EditLinkWorkspace,
    db: ReadDbDep,
    tus_resumable: TusResumable = None,
) -> Response:
    """tus: how many bytes the server has (resume from Upload-Offset)."""
    answer = _offset_response(db, workspace.id, upload_id, tus_resumable)
    answer.headers.update(SHARED_HEADERS)
    return answer


@session_router.patch(
    "/{upload_id}",
    status_code=204,
    responses={**SESSION_RESPONSES, **APPENDED},
    openapi_extra=PATCH_EXTRA,
)
async def append_session_upload(
    upload_id: str,
    workspace: EditLinkWorkspace,
    request: Request,
    settings: SettingsDep,
    sessions: SessionsDep,
    blobs: BlobsDep,
    tus_resumable: TusResumable = None,
    upload_offset: UploadOffset = None,
    upload_length: UploadLength = None,
) -> Response:
    """tus: append the body at Upload-Offset (409 when it is not the server's offset)."""
    answer = await _append_upload(
        upload_id,
        workspace.id,
        request,
        settings,
        sessions,
        blobs,
        tus_resumable,
        upload_offset,
        upload_length,
    )
    answer.headers.update(SHARED_HEADERS)
    return answer


@session_router.delete("/{upload_id}", status_code=204, responses=SESSION_RESPONSES)
def terminate_session_upload(
    upload_id: str,
    workspace: EditLinkWorkspace,
    db: DbDep,
    blobs: BlobsDep,
    tus_resumable: TusResumable = None,
) -> Response:
    """tus termination: forget an unfinished upload and its bytes."""
    answer = _terminate(db, blobs, workspace.id, upload_id, tus_resumable)
    answer.headers.update(SHARED_HEADERS)
    return answer


@session_router.get("/{upload_id}", response_model=UploadPublic, responses=SESSION_RESPONSES)
def read_session_upload(
    upload_id: str, workspace: EditLinkWorkspace, db: ReadDbDep, response: Response
) -> UploadPublic:
    """Not tus: an upload's state, and the recording it became once complete."""
    response.headers.update(SHARED_HEADERS)
    return _public(db, workspace.id, upload_id)
