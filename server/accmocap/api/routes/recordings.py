"""Recordings: the raw-body upload, the list, one recording, its frames, audio and events."""

from __future__ import annotations

import asyncio
import json
import os
import tempfile
import time
from typing import Annotated

from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, StreamingResponse
from sqlalchemy import func, select
from sqlalchemy.orm import Session
from starlette.background import BackgroundTask

from accmocap.api.body_stream import BodyTooLarge, declared_length, stream_body_to
from accmocap.api.calibrated import calibrate_values
from accmocap.api.deps import BlobsDep, DbDep, SessionsDep, SettingsDep
from accmocap.api.errors import ApiError
from accmocap.api.frames_binary import encode_frames
from accmocap.api.ingest import ingest, parse_sensor_list
from accmocap.api.models import (
    ErrorBody,
    JobEvent,
    RecordingList,
    RecordingPublic,
    RecordingUpdate,
    SensorMap,
    no_control_chars,
)
from accmocap.jobs.queue import DONE, FAILED
from accmocap.storage.blobs import (
    audio_key,
    frames_csv_key,
    frames_npz_key,
    upload_key,
)
from accmocap.storage.frames import load_frames_npz
from accmocap.storage.models import Job, Recording, looks_like_id, new_id

router = APIRouter(prefix="/recordings", tags=["recordings"])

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
    404: {"model": ErrorBody, "description": "no such recording"},
    409: {"model": ErrorBody, "description": "not decoded (yet), or calibration missing"},
    422: {"model": ErrorBody, "description": "bad input"},
}


def latest_job(db: Session, recording_id: str) -> Job | None:
    return db.scalars(
        select(Job).where(Job.recording_id == recording_id).order_by(Job.id.desc()).limit(1)
    ).first()


def consistent(db: Session, rec: Recording, job: Job | None) -> Recording:
    """The recording as of its job's state: under PostgreSQL's READ COMMITTED the two rows may
    have been read on either side of the worker's commit (job done, results not yet seen)."""
    if job is not None and job.status == DONE and rec.frame_count is None:
        db.refresh(rec)
    return rec


def to_public(rec: Recording, job: Job | None) -> RecordingPublic:
    return RecordingPublic(
        id=rec.id,
        name=rec.name,
        sensors=SensorMap(**(rec.sensors or {})),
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
        frame_count=rec.frame_count,
        report=rec.report,
    )


def get_recording(db: Session, recording_id: str) -> Recording:
    rec = db.get(Recording, recording_id) if looks_like_id(recording_id) else None
    if rec is None:
        raise ApiError(404, f"no recording {recording_id[:64]!r}: it may have been deleted")
    return rec


def require_done(db: Session, rec: Recording) -> None:
    job = latest_job(db, rec.id)
    if job is None or job.status == FAILED:
        why = job.error if job else "it has no decode job"
        raise ApiError(409, f"the recording could not be decoded: {why}")
    if job.status != DONE:
        raise ApiError(
            409,
            f"the recording is still {job.status} ({job.progress:.0%}): "
            f"follow /api/recordings/{rec.id}/events and try again when it is done",
        )


@router.post(
    "",
    status_code=201,
    response_model=RecordingPublic,
    responses={
        413: {"model": ErrorBody, "description": "larger than the upload limit"},
        415: {"model": ErrorBody, "description": "the body is not audio/wav"},
        422: {"model": ErrorBody, "description": "not a stereo sound file"},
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
    request: Request,
    response: Response,
    settings: SettingsDep,
    sessions: SessionsDep,
    blobs: BlobsDep,
    name: Annotated[str, Query(max_length=255)] = "",
    sensors: Annotated[
        str | None, Query(max_length=400, description="serials at s1..s5, comma-separated")
    ] = None,
) -> RecordingPublic:
    """Upload a recording as the raw request body; it is checked, stored and queued."""
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype not in WAV_TYPES:
        raise ApiError(
            415,
            f"the body's Content-Type is {ctype or 'missing'!r}: send the WAV file itself "
            "with Content-Type: audio/wav (or use the resumable /api/uploads)",
        )
    sensor_map = parse_sensor_list(sensors)
    try:
        no_control_chars(name)
    except ValueError as exc:
        raise ApiError(422, f"name: {exc}") from None
    length = declared_length(request)
    if length is not None and length > settings.max_upload_bytes:
        raise BodyTooLarge(settings.max_upload_bytes)
    key = upload_key(new_id())
    try:
        with blobs.open_append(key) as fh:
            _written, disconnected = await stream_body_to(request, fh, settings.max_upload_bytes)
        if disconnected:
            raise ApiError(400, "the connection closed before the whole file arrived")

        def _ingest() -> RecordingPublic:
            with sessions() as db:
                rec = ingest(db, blobs, key, name=name, sensors=sensor_map)
                return to_public(rec, latest_job(db, rec.id))

        public = await run_in_threadpool(_ingest)
    finally:
        blobs.delete(key)
    response.headers["Location"] = f"/api/recordings/{public.id}"
    return public


@router.get("", response_model=RecordingList)
def list_recordings(
    db: DbDep,
    limit: Annotated[int, Query(ge=1, le=500)] = 100,
    offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
) -> RecordingList:
    """Recordings, newest first."""
    recs = db.scalars(
        select(Recording)
        .order_by(Recording.created_at.desc(), Recording.id.desc())
        .limit(limit)
        .offset(offset)
    ).all()
    jobs: dict[str, Job] = {}
    if recs:
        for job in db.scalars(
            select(Job).where(Job.recording_id.in_([r.id for r in recs])).order_by(Job.id)
        ):
            jobs[job.recording_id] = job
    count = db.scalar(select(func.count()).select_from(Recording)) or 0
    items = [to_public(consistent(db, r, jobs.get(r.id)), jobs.get(r.id)) for r in recs]
    return RecordingList(items=items, count=count)


@router.get("/{recording_id}", response_model=RecordingPublic, responses=ERRORS)
def read_recording(recording_id: str, db: DbDep) -> RecordingPublic:
    """A recording: its audio format, decode status, progress, error and the decoder's report."""
    rec = get_recording(db, recording_id)
    job = latest_job(db, rec.id)
    return to_public(consistent(db, rec, job), job)


@router.patch("/{recording_id}", response_model=RecordingPublic, responses=ERRORS)
def update_recording(recording_id: str, body: RecordingUpdate, db: DbDep) -> RecordingPublic:
    """Rename a recording or set which sensor serial sits at each position."""
    rec = get_recording(db, recording_id)
    if body.name is not None:
        rec.name = body.name
    if body.sensors is not None:
        rec.sensors = body.sensors.model_dump()
    db.commit()
    return to_public(rec, latest_job(db, rec.id))


@router.delete("/{recording_id}", status_code=204, responses=ERRORS)
def delete_recording(recording_id: str, db: DbDep, blobs: BlobsDep) -> Response:
    rec = get_recording(db, recording_id)
    db.delete(rec)
    db.commit()
    for key in (audio_key(rec.id), frames_csv_key(rec.id), frames_npz_key(rec.id)):
        blobs.delete(key)
    return Response(status_code=204)


@router.get(
    "/{recording_id}/frames.csv",
    response_class=FileResponse,
    responses={**ERRORS, 200: {"content": {"text/csv": {}}, "description": "frames.csv"}},
)
def read_frames_csv(
    recording_id: str,
    db: DbDep,
    blobs: BlobsDep,
    calibrated: Annotated[bool, Query(description="values in g (range calibrated)")] = False,
):
    """The decoded frames exactly as `accmocap decode` writes frames.csv."""
    rec = get_recording(db, recording_id)
    require_done(db, rec)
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


@router.get(
    "/{recording_id}/frames.bin",
    response_class=Response,
    responses={
        **ERRORS,
        200: {
            "content": {FRAMES_BINARY_TYPE: {"schema": {"type": "string", "format": "binary"}}},
            "description": "the frames in the binary form of shared/frames-binary.md",
        },
    },
)
def read_frames_binary(
    recording_id: str,
    db: DbDep,
    blobs: BlobsDep,
    calibrated: Annotated[bool, Query(description="values in g (range calibrated)")] = False,
) -> Response:
    """The decoded frames, compact and columnar, for the web (shared/frames-binary.md)."""
    rec = get_recording(db, recording_id)
    require_done(db, rec)
    t_s, values, flags = load_frames_npz(blobs.local_path(frames_npz_key(rec.id)))
    if calibrated:
        values = calibrate_values(db, rec, values)
    body = encode_frames(t_s, values, flags, calibrated=calibrated)
    return Response(body, media_type=FRAMES_BINARY_TYPE)


@router.head("/{recording_id}/audio", include_in_schema=False)
@router.get(
    "/{recording_id}/audio",
    response_class=FileResponse,
    responses={
        **ERRORS,
        200: {"content": {"audio/wav": {}}, "description": "the audio as uploaded"},
        206: {"content": {"audio/wav": {}}, "description": "the requested byte range"},
        416: {"model": ErrorBody, "description": "the range is outside the file"},
    },
)
def read_audio(recording_id: str, db: DbDep, blobs: BlobsDep):
    """The audio as uploaded; Range requests are answered 206 (seeking in a player)."""
    rec = get_recording(db, recording_id)
    media = (
        "audio/wav" if rec.audio_format.upper().startswith("WAV") else "application/octet-stream"
    )
    return FileResponse(
        blobs.local_path(audio_key(rec.id)), media_type=media, filename=f"{rec.id}.wav"
    )


def _event(name: str, data: dict, event_id: int) -> str:
    return f"id: {event_id}\nevent: {name}\ndata: {json.dumps(data)}\n\n"


@router.get(
    "/{recording_id}/events",
    response_class=StreamingResponse,
    responses={
        **ERRORS,
        200: {
            "content": {"text/event-stream": {}},
            "description": "server-sent events `progress`, then `done` or `failed`; "
            "data: JobEvent JSON",
        },
    },
)
async def recording_events(
    recording_id: str, request: Request, sessions: SessionsDep, settings: SettingsDep
):
    """Decode progress as server-sent events, read from the database (any API process)."""

    def _read() -> JobEvent | None:
        with sessions() as db:
            job = latest_job(db, recording_id)
            if job is None:
                return None
            return JobEvent(status=job.status, progress=job.progress, error=job.error)

    first = await run_in_threadpool(_read) if looks_like_id(recording_id) else None
    if first is None:
        raise ApiError(404, f"no recording {recording_id[:64]!r}: it may have been deleted")

    async def stream():
        yield "retry: 2000\n\n"
        event_id = 0
        last: JobEvent | None = None
        last_sent = time.monotonic()
        current: JobEvent | None = first
        while True:
            if current is None:
                yield _event(
                    "failed",
                    {"status": "failed", "progress": 0.0, "error": "the recording was deleted"},
                    event_id,
                )
                return
            if current != last:
                event_id += 1
                name = current.status if current.status in (DONE, FAILED) else "progress"
                yield _event(name, current.model_dump(), event_id)
                last, last_sent = current, time.monotonic()
                if current.status in (DONE, FAILED):
                    return
            elif time.monotonic() - last_sent > settings.events_keepalive_s:
                yield ": keepalive\n\n"
                last_sent = time.monotonic()
            if await request.is_disconnected():
                return
            await asyncio.sleep(settings.events_poll_s)
            current = await run_in_threadpool(_read)

    return StreamingResponse(
        stream(),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
    )
