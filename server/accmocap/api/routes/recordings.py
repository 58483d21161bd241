"""Recordings of a workspace (``/api/w/{workspace_token}/recordings``: the raw-body upload,
the list, one recording, its frames, audio and events), the read-only view a session's
links have of the recordings that session uses (``/api/s/{token}/recordings``), and what a
session's edit link may do with its workspace's recordings (``/api/s/{token}/workspace/
recordings``: list them, read one, rename one, set its board)."""

from __future__ import annotations

import os
import tempfile
from typing import Annotated

import numpy as np
from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, StreamingResponse
from sqlalchemy import func, select
from sqlalchemy.orm import Session, sessionmaker
from starlette.background import BackgroundTask

from accmocap.api import queries
from accmocap.api.body_stream import BodyTooLarge, declared_length, stream_body_to
from accmocap.api.calibrated import calibrate_values
from accmocap.api.deps import (
    SHARED_HEADERS,
    BlobsDep,
    DbDep,
    EditLinkWorkspace,
    ReadDbDep,
    ReadViewLink,
    SessionsDep,
    SettingsDep,
    Workspace,
)
from accmocap.api.errors import ApiError
from accmocap.api.events import EventHub, stream_events
from accmocap.api.frames_binary import encode_frames
from accmocap.api.ingest import check_board, ingest, parse_sensor_list
from accmocap.api.models import (
    ErrorBody,
    JobEvent,
    RecordingBoard,
    RecordingList,
    RecordingPublic,
    RecordingRename,
    RecordingUpdate,
    SensorMap,
    no_control_chars,
)
from accmocap.api.tus import media_type
from accmocap.jobs.queue import DONE, FAILED
from accmocap.storage.blobs import (
    LocalBlobStore,
    audio_key,
    frames_csv_key,
    frames_npz_key,
    upload_key,
)
from accmocap.storage.frames import load_frames_npz, map_frames_npz
from accmocap.storage.models import Board, Job, Recording, new_id

router = APIRouter(prefix="/w/{workspace_token}/recordings", tags=["recordings"])
session_router = APIRouter(prefix="/s/{token}/recordings", tags=["sessions"])
# what an edit link may add to its session: the recordings of the session's workspace
session_workspace_router = APIRouter(prefix="/s/{token}/workspace", tags=["sessions"])

WAV_TYPES = {
    "audio/wav",
    "audio/x-wav",
    "audio/wave",
    "audio/vnd.wave",
    "audio/x-pn-wav",
    "application/octet-stream",
}
FRAMES_BINARY_TYPE = "application/vnd.accmocap.frames"
ERRORS = {
    404: {"model": ErrorBody, "description": "no such recording here"},
    409: {"model": ErrorBody, "description": "not decoded (yet), or calibration missing"},
    422: {"model": ErrorBody, "description": "bad input"},
}
CSV_ANSWER = {200: {"content": {"text/csv": {}}, "description": "frames.csv"}}
BIN_ANSWER = {
    200: {
        "content": {FRAMES_BINARY_TYPE: {"schema": {"type": "string", "format": "binary"}}},
        "description": "the frames in the binary form of shared/frames-binary.md (a range of "
        "them with `first` and `count`)",
        "headers": {
            "Accmocap-Frames-Total": {
                "description": "how many frames the recording has in all",
                "schema": {"type": "integer"},
            },
            "Accmocap-Frames-First": {
                "description": "the index of the first frame in this body",
                "schema": {"type": "integer"},
            },
            "Accmocap-Frames-Last-T": {
                "description": "t of the recording's last frame (s), for a timeline's length",
                "schema": {"type": "number"},
            },
        },
    }
}
AUDIO_ANSWER = {
    200: {"content": {"audio/wav": {}}, "description": "the audio as uploaded"},
    206: {"content": {"audio/wav": {}}, "description": "the requested byte range"},
    416: {"model": ErrorBody, "description": "the range is outside the file"},
}
EVENTS_ANSWER = {
    200: {
        "content": {"text/event-stream": {}},
        "description": "server-sent events `progress`, then `done` or `failed`; "
        "data: JobEvent JSON",
    },
    503: {"model": ErrorBody, "description": "too many progress streams open"},
}
Calibrated = Annotated[bool, Query(description="values in g (range calibrated)")]
FirstFrame = Annotated[
    int, Query(ge=0, description="index of the first frame to send (to load progressively)")
]
FrameCount = Annotated[
    int | None, Query(ge=0, description="how many frames from `first` (default: all the rest)")
]


def consistent(db: Session, rec: Recording, job: Job | None) -> Recording:
    """The recording as of its job's state: under PostgreSQL's READ COMMITTED the two rows may
    have been read on either side of the worker's commit (job done, results not yet seen)."""
    if job is not None and job.status == DONE and rec.frame_count is None:
        db.refresh(rec)
    return rec


def to_public(
    rec: Recording, job: Job | None, board: Board | None = None, note: str | None = None
) -> RecordingPublic:
    """``board``: the recording's board (its serials fill the positions the recording's own
    sensor map leaves empty); ``note``: queries.job_note."""
    return RecordingPublic(
        id=rec.id,
        name=rec.name,
        sensors=SensorMap(**queries.merged_sensors(rec.sensors, board)),
        board_id=rec.board_id,
        created_at=rec.created_at,
        size_bytes=rec.size_bytes,
        sample_rate_hz=rec.sample_rate_hz,
        channels=rec.channels,
        audio_frames=rec.audio_frames,
        audio_format=rec.audio_format,
        audio_subtype=rec.audio_subtype,
        duration_s=rec.duration_s,
        status=job.status if job else FAILED,
        progress=job.progress if job else 0.0,
        error=job.error if job else "no decode job was made for this recording",
        attempts=job.attempts if job else 0,
        note=note,
        frame_count=rec.frame_count,
        report=rec.report,
    )


def _publics(db: Session, recs: list[Recording]) -> list[RecordingPublic]:
    jobs: dict[str, Job] = {}
    earlier: dict[str, int] = {}  # jobs before the latest, per recording
    if recs:
        for job in db.scalars(
            select(Job).where(Job.recording_id.in_([r.id for r in recs])).order_by(Job.id)
        ):
            if job.recording_id in jobs:
                earlier[job.recording_id] = earlier.get(job.recording_id, 0) + 1
            jobs[job.recording_id] = job
    ids = {r.board_id for r in recs if r.board_id}
    boards = {b.id: b for b in db.scalars(select(Board).where(Board.id.in_(ids)))} if ids else {}
    return [
        to_public(
            consistent(db, r, jobs.get(r.id)),
            jobs.get(r.id),
            boards.get(r.board_id or ""),
            queries.job_note(db, jobs.get(r.id), earlier.get(r.id, 0)),
        )
        for r in recs
    ]


def _one(db: Session, rec: Recording) -> RecordingPublic:
    job = queries.latest_job(db, rec.id)
    board = db.get(Board, rec.board_id) if rec.board_id else None
    return to_public(consistent(db, rec, job), job, board, queries.job_note(db, job))


# -- answers both views share ---------------------------------------------------------------
def _frames_csv(
    db: Session, blobs: LocalBlobStore, rec: Recording, calibrated: bool, events: str
) -> FileResponse:
    queries.require_done(db, rec, events)
    from accmocap.decode.result import write_frames_csv

    filename = f"{rec.id}-frames{'-g' if calibrated else ''}.csv"
    if not calibrated:
        key = frames_csv_key(rec.id)
        if blobs.size(key) is None:  # the worker writes it just after `done`; not yet
            with blobs.writing(key) as tmp:
                write_frames_csv(tmp, *load_frames_npz(blobs.local_path(frames_npz_key(rec.id))))
        return FileResponse(blobs.local_path(key), media_type="text/csv", filename=filename)
    t_s, values, flags = load_frames_npz(blobs.local_path(frames_npz_key(rec.id)))
    values_g = calibrate_values(db, rec, values)
    fd, tmp = tempfile.mkstemp(suffix=".csv")
    os.close(fd)
    write_frames_csv(tmp, t_s, values_g, flags)
    return FileResponse(
        tmp, media_type="text/csv", filename=filename, background=BackgroundTask(os.unlink, tmp)
    )


def _frames_bin(
    db: Session,
    blobs: LocalBlobStore,
    rec: Recording,
    calibrated: bool,
    events: str,
    first: int = 0,
    count: int | None = None,
) -> Response:
    """Frames first .. first + count - 1 (clipped to the recording) in the binary form; the
    headers say how many there are in all and the last one's t, so a page can lay out its
    timeline from the first range (shared/frames-binary.md, "Ranges")."""
    queries.require_done(db, rec, events)
    t_s, values, flags = map_frames_npz(blobs.local_path(frames_npz_key(rec.id)))
    total = int(t_s.shape[0])
    end = total if count is None else min(total, first + count)
    part = slice(min(first, total), end)
    values = np.asarray(values[part])
    if calibrated:
        values = calibrate_values(db, rec, values)
    body = encode_frames(
        np.asarray(t_s[part]), values, np.asarray(flags[part]), calibrated=calibrated
    )
    headers = {
        "Accmocap-Frames-Total": str(total),
        "Accmocap-Frames-First": str(part.start),
        "Accmocap-Frames-Last-T": repr(float(t_s[-1])) if total else "0.0",
    }
    return Response(body, media_type=FRAMES_BINARY_TYPE, headers=headers)


def _audio(blobs: LocalBlobStore, rec: Recording, headers: dict[str, str]) -> FileResponse:
    media = (
        "audio/wav" if rec.audio_format.upper().startswith("WAV") else "application/octet-stream"
    )
    return FileResponse(
        blobs.local_path(audio_key(rec.id)),
        media_type=media,
        filename=f"{rec.id}.wav",
        headers=headers,
    )


def _job_event(db: Session, recording_id: str) -> JobEvent | None:
    job = queries.latest_job(db, recording_id)
    if job is None:
        return None
    return JobEvent(
        status=job.status, progress=job.progress, error=job.error, note=queries.job_note(db, job)
    )


def _events(request: Request, recording_id: str, first: JobEvent | None) -> StreamingResponse:
    if first is None:
        raise queries.no_recording(recording_id)
    hub: EventHub = request.app.state.events
    hub.check_capacity()
    keepalive = request.app.state.settings.events_keepalive_s
    return StreamingResponse(
        stream_events(hub, recording_id, first, keepalive),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
    )


# -- the workspace's view ------------------------------------------------------------------
def _events_url(token: str, rec_id: str) -> str:
    return f"/api/w/{token}/recordings/{rec_id}/events"


@router.post(
    "",
    status_code=201,
    response_model=RecordingPublic,
    responses={
        413: {"model": ErrorBody, "description": "larger than the upload limit"},
        415: {"model": ErrorBody, "description": "the body is not audio/wav"},
        422: {"model": ErrorBody, "description": "not a stereo sound file"},
        507: {"model": ErrorBody, "description": "a quota or the server's disk is full"},
    },
    openapi_extra={
        "requestBody": {
            "required": True,
            "description": "The WAV file itself, as recorded.",
            "content": {
                "audio/wav": {"schema": {"type": "string", "format": "binary"}},
                "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
            },
        }
    },
)
async def upload_recording(
    workspace_token: str,
    workspace: Workspace,
    request: Request,
    response: Response,
    settings: SettingsDep,
    sessions: SessionsDep,
    blobs: BlobsDep,
    name: Annotated[str, Query(max_length=255)] = "",
    sensors: Annotated[
        str | None, Query(max_length=400, description="serials at s1..s5, comma-separated")
    ] = None,
    board: Annotated[
        str | None, Query(max_length=64, description="the board it was recorded with (its id)")
    ] = None,
) -> RecordingPublic:
    """Upload a recording as the raw request body; it is checked, stored and queued. With a
    ``board`` it knows its serials from the board and is decoded with the board's profile."""
    ctype = media_type(request)
    if ctype not in WAV_TYPES:
        raise ApiError(
            415,
            f"the body's Content-Type is {ctype[:60] or 'missing'!r}: send the WAV file itself "
            "with Content-Type: audio/wav (or use the resumable uploads)",
        )
    sensor_map = parse_sensor_list(sensors)
    try:
        no_control_chars(name)
    except ValueError as exc:
        raise ApiError(422, f"name: {exc}") from None
    length = declared_length(request)
    if length is not None and length > settings.max_upload_bytes:
        raise BodyTooLarge(settings.max_upload_bytes)
    queries.check_disk(settings)

    def _quota() -> str | None:
        with sessions() as db:
            board_id = check_board(db, workspace.id, board)
            queries.check_upload_quota(db, settings, workspace.id, length or 0)
            return board_id

    board_id = await run_in_threadpool(_quota)
    key = upload_key(new_id())
    try:
        with blobs.open_append(key) as fh:
            _written, disconnected = await stream_body_to(request, fh, settings.max_upload_bytes)
        if disconnected:
            raise ApiError(400, "the connection closed before the whole file arrived")

        def _ingest() -> RecordingPublic:
            with sessions() as db:
                rec = ingest(
                    db,
                    blobs,
                    key,
                    workspace_id=workspace.id,
                    name=name,
                    sensors=sensor_map,
                    board_id=board_id,
                )
                return _one(db, rec)

        public = await run_in_threadpool(_ingest)
    finally:
        blobs.delete(key)
    response.headers["Location"] = f"/api/w/{workspace_token}/recordings/{public.id}"
    return public


@router.get("", response_model=RecordingList)
def list_recordings(
    workspace: Workspace,
    db: ReadDbDep,
    limit: Annotated[int, Query(ge=1, le=500)] = 100,
    offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
) -> RecordingList:
    """The workspace's recordings, newest first."""
    return _workspace_recordings(db, workspace.id, limit, offset)


def _workspace_recordings(db: Session, workspace_id: str, limit: int, offset: int) -> RecordingList:
    recs = list(
        db.scalars(
            select(Recording)
            .where(Recording.workspace_id == workspace_id)
            .order_by(Recording.created_at.desc(), Recording.id.desc())
            .limit(limit)
            .offset(offset)
        ).all()
    )
    count = db.scalar(
        select(func.count()).select_from(Recording).where(Recording.workspace_id == workspace_id)
    )
    return RecordingList(items=_publics(db, recs), count=count or 0)


@router.get("/{recording_id}", response_model=RecordingPublic, responses=ERRORS)
def read_recording(recording_id: str, workspace: Workspace, db: ReadDbDep) -> RecordingPublic:
    """A recording: its audio format, decode status, progress, error and the decoder's report."""
    return _one(db, queries.recording_in(db, [workspace.id], recording_id))


@router.patch("/{recording_id}", response_model=RecordingPublic, responses=ERRORS)
def update_recording(
    recording_id: str, body: RecordingUpdate, workspace: Workspace, db: DbDep
) -> RecordingPublic:
    """Rename a recording, set the board it was made with (``board_id``, null for none) or
    its own serials (they override the board's at the positions they name)."""
    rec = queries.recording_in(db, [workspace.id], recording_id)
    if body.name is not None:
        rec.name = body.name
    if body.sensors is not None:
        rec.sensors = body.sensors.model_dump()
    if "board_id" in body.model_fields_set:
        _set_board(db, workspace.id, rec, body.board_id)
    db.commit()
    return _one(db, rec)


def _set_board(db: Session, workspace_id: str, rec: Recording, board_id: str | None) -> None:
    """The board a recording was made with (one of its workspace's; None: none). Not
    committed. It is decoded again with the new board's profile where it came from another."""
    board = queries.board_in(db, workspace_id, board_id) if board_id else None
    old = db.get(Board, rec.board_id) if rec.board_id else None
    rec.board_id = board.id if board else None
    queries.redecode_for_profile(
        db, rec, old.profile_id if old else None, board.profile_id if board else None
    )


@router.delete("/{recording_id}", status_code=204, responses=ERRORS)
def delete_recording(
    recording_id: str, workspace: Workspace, db: DbDep, blobs: BlobsDep
) -> Response:
    """Delete a recording, its audio and its frames."""
    rec = queries.recording_in(db, [workspace.id], recording_id)
    db.delete(rec)
    db.commit()
    for key in (audio_key(rec.id), frames_csv_key(rec.id), frames_npz_key(rec.id)):
        blobs.delete(key)
    return Response(status_code=204)


@router.get(
    "/{recording_id}/frames.csv",
    response_class=FileResponse,
    responses={**ERRORS, **CSV_ANSWER},
)
def read_frames_csv(
    workspace_token: str,
    recording_id: str,
    workspace: Workspace,
    db: ReadDbDep,
    blobs: BlobsDep,
    calibrated: Calibrated = False,
) -> FileResponse:
    """The decoded frames exactly as `accmocap decode` writes frames.csv."""
    rec = queries.recording_in(db, [workspace.id], recording_id)
    return _frames_csv(db, blobs, rec, calibrated, _events_url(workspace_token, rec.id))


@router.get(
    "/{recording_id}/frames.bin",
    response_class=Response,
    responses={**ERRORS, **BIN_ANSWER},
)
def read_frames_binary(
    workspace_token: str,
    recording_id: str,
    workspace: Workspace,
    db: ReadDbDep,
    blobs: BlobsDep,
    calibrated: Calibrated = False,
    first: FirstFrame = 0,
    count: FrameCount = None,
) -> Response:
    """The decoded frames, compact and columnar, for the web (shared/frames-binary.md)."""
    rec = queries.recording_in(db, [workspace.id], recording_id)
    events = _events_url(workspace_token, rec.id)
    return _frames_bin(db, blobs, rec, calibrated, events, first, count)


@router.head("/{recording_id}/audio", include_in_schema=False)
@router.get(
    "/{recording_id}/audio", response_class=FileResponse, responses={**ERRORS, **AUDIO_ANSWER}
)
def read_audio(
    recording_id: str, workspace: Workspace, db: ReadDbDep, blobs: BlobsDep
) -> FileResponse:
    """The audio as uploaded; Range requests are answered 206 (seeking in a player)."""
    return _audio(blobs, queries.recording_in(db, [workspace.id], recording_id), {})


@router.get(
    "/{recording_id}/events",
    response_class=StreamingResponse,
    responses={**ERRORS, **EVENTS_ANSWER},
)
async def recording_events(
    recording_id: str, workspace: Workspace, request: Request
) -> StreamingResponse:
    """Decode progress as server-sent events, read from the database (any API process)."""

    def _first() -> JobEvent | None:
        with request.app.state.read_sessions() as db:
            queries.recording_in(db, [workspace.id], recording_id)
            return _job_event(db, recording_id)

    return _events(request, recording_id, await run_in_threadpool(_first))


@session_workspace_router.get(
    "/recordings",
    response_model=RecordingList,
    responses={
        403: {"model": ErrorBody, "description": "a view link cannot add takes"},
        404: ERRORS[404],
    },
)
def list_session_workspace_recordings(
    workspace: EditLinkWorkspace,
    db: ReadDbDep,
    response: Response,
    limit: Annotated[int, Query(ge=1, le=500)] = 100,
    offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
) -> RecordingList:
    """Through a session's edit link: the recordings of the session's workspace, newest first
    (the takes it may add; a view link is 403)."""
    response.headers.update(SHARED_HEADERS)
    return _workspace_recordings(db, workspace.id, limit, offset)


@session_workspace_router.patch(
    "/recordings/{recording_id}",
    response_model=RecordingPublic,
    responses={
        403: {"model": ErrorBody, "description": "a view link cannot rename takes"},
        404: ERRORS[404],
    },
)
def rename_session_workspace_recording(
    recording_id: str,
    body: RecordingRename,
    workspace: EditLinkWorkspace,
    db: DbDep,
    response: Response,
) -> RecordingPublic:
    """Through a session's edit link: rename one of the session's workspace's recordings (the
    Takes panel's rename; a view link is 403). Its board is set with PUT .../board; its own
    serials stay the workspace's to set."""
    response.headers.update(SHARED_HEADERS)
    rec = queries.recording_in(db, [workspace.id], recording_id)
    rec.name = body.name
    db.commit()
    return _one(db, rec)


@session_workspace_router.get(
    "/recordings/{recording_id}",
    response_model=RecordingPublic,
    responses={
        403: {"model": ErrorBody, "description": "a view link reads the session's takes only"},
        404: ERRORS[404],
    },
)
def read_session_workspace_recording(
    recording_id: str, workspace: EditLinkWorkspace, db: ReadDbDep, response: Response
) -> RecordingPublic:
    """Through a session's edit link: one recording of the session's workspace (a take just
    added, a live one say, whose status the page follows before the session is saved with it;
    a view link is 403)."""
    response.headers.update(SHARED_HEADERS)
    return _one(db, queries.recording_in(db, [workspace.id], recording_id))


@session_workspace_router.put(
    "/recordings/{recording_id}/board",
    response_model=RecordingPublic,
    responses={
        403: {"model": ErrorBody, "description": "a view link cannot change takes"},
        404: {"model": ErrorBody, "description": "no such recording, or board, here"},
        422: ERRORS[422],
    },
)
def set_session_workspace_recording_board(
    recording_id: str,
    body: RecordingBoard,
    workspace: EditLinkWorkspace,
    db: DbDep,
    response: Response,
) -> RecordingPublic:
    """Through a session's edit link: the board one of the session's workspace's recordings
    was made with (one of that workspace's boards; null for none). It is decoded again with the
    board's profile where its frames came from another, as the workspace's own PATCH does; a
    view link is 403."""
    response.headers.update(SHARED_HEADERS)
    rec = queries.recording_in(db, [workspace.id], recording_id)
    _set_board(db, workspace.id, rec, body.board_id)
    db.commit()
    return _one(db, rec)


# -- a session's view: the recordings it uses, read only ------------------------------------
def _s_events_url(token: str, rec_id: str) -> str:
    return f"/api/s/{token}/recordings/{rec_id}/events"


@session_router.get("", response_model=RecordingList, responses={404: ERRORS[404]})
def list_session_recordings(
    linked: ReadViewLink, db: ReadDbDep, response: Response
) -> RecordingList:
    """The recordings this session uses (in the order its document names them)."""
    response.headers.update(SHARED_HEADERS)
    ids = queries.session_recording_ids(linked.session.document)
    spaces = queries.session_workspaces(db, linked.session)
    recs = (
        list(
            db.scalars(
                select(Recording)
                .where(Recording.id.in_(ids), Recording.workspace_id.in_(spaces))
                .order_by(Recording.created_at, Recording.id)
            )
        )
        if ids
        else []
    )
    return RecordingList(items=_publics(db, recs), count=len(recs))


@session_router.get("/{recording_id}", response_model=RecordingPublic, responses=ERRORS)
def read_session_recording(
    recording_id: str, linked: ReadViewLink, db: ReadDbDep, response: Response
) -> RecordingPublic:
    """One of the session's recordings."""
    response.headers.update(SHARED_HEADERS)
    return _one(db, queries.session_recording(db, linked.session, recording_id))


@session_router.get(
    "/{recording_id}/frames.csv",
    response_class=FileResponse,
    responses={**ERRORS, **CSV_ANSWER},
)
def read_session_frames_csv(
    token: str,
    recording_id: str,
    linked: ReadViewLink,
    db: ReadDbDep,
    blobs: BlobsDep,
    calibrated: Calibrated = False,
) -> FileResponse:
    """frames.csv of one of the session's recordings."""
    rec = queries.session_recording(db, linked.session, recording_id)
    answer = _frames_csv(db, blobs, rec, calibrated, _s_events_url(token, rec.id))
    answer.headers.update(SHARED_HEADERS)
    return answer


@session_router.get(
    "/{recording_id}/frames.bin",
    response_class=Response,
    responses={**ERRORS, **BIN_ANSWER},
)
def read_session_frames_binary(
    token: str,
    recording_id: str,
    linked: ReadViewLink,
    db: ReadDbDep,
    blobs: BlobsDep,
    calibrated: Calibrated = False,
    first: FirstFrame = 0,
    count: FrameCount = None,
) -> Response:
    """The binary frames of one of the session's recordings."""
    rec = queries.session_recording(db, linked.session, recording_id)
    events = _s_events_url(token, rec.id)
    answer = _frames_bin(db, blobs, rec, calibrated, events, first, count)
    answer.headers.update(SHARED_HEADERS)
    return answer


@session_router.head("/{recording_id}/audio", include_in_schema=False)
@session_router.get(
    "/{recording_id}/audio", response_class=FileResponse, responses={**ERRORS, **AUDIO_ANSWER}
)
def read_session_audio(
    recording_id: str, linked: ReadViewLink, db: ReadDbDep, blobs: BlobsDep
) -> FileResponse:
    """The audio of one of the session's recordings."""
    return _audio(
        blobs, queries.session_recording(db, linked.session, recording_id), SHARED_HEADERS
    )


@session_router.get(
    "/{recording_id}/events",
    response_class=StreamingResponse,
    responses={**ERRORS, **EVENTS_ANSWER},
)
async def session_recording_events(
    token: str, recording_id: str, request: Request
) -> StreamingResponse:
    """Decode progress of one of the session's recordings, as server-sent events."""

    def _first() -> JobEvent | None:
        with request.app.state.read_sessions() as db:
            found = queries.link_by_token(db, token)
            if found is None:
                raise ApiError(404, "this link is unknown or was revoked", SHARED_HEADERS)
            queries.session_recording(db, found[1], recording_id)
            return _job_event(db, recording_id)

    return _events(request, recording_id, await run_in_threadpool(_first))


def read_job_event(read_sessions: sessionmaker[Session], recording_id: str) -> JobEvent | None:
    """The event stream's poll: the job's state now, its note included (None once the
    recording is gone)."""
    with read_sessions() as db:
        return _job_event(db, recording_id)
