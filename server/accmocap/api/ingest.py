"""From an uploaded file to a recording with a queued decode job (both upload routes)."""

from __future__ import annotations

import logging

from pydantic import ValidationError
from sqlalchemy.orm import Session

from accmocap.api.audio_check import check_audio
from accmocap.api.errors import ApiError
from accmocap.api.models import SENSOR_POSITIONS, SensorMap
from accmocap.jobs import queue
from accmocap.storage.blobs import LocalBlobStore, audio_key
from accmocap.storage.models import Board, Recording, looks_like_id, new_id

log = logging.getLogger("accmocap.api")


def parse_sensor_list(text: str | None) -> SensorMap:
    """``"A17,B03,,C11,D02"``: the serials at s1..s5 in order; blank for none."""
    if not text:
        return SensorMap()
    parts = [p.strip() for p in text.split(",")]
    if len(parts) > len(SENSOR_POSITIONS) or any(len(p) > 64 for p in parts):
        raise ApiError(
            422,
            "sensors: give at most five serials separated by commas, in the order s1..s5 "
            '(blank for an empty position), e.g. "A17,B03,,C11,D02"',
        )
    try:
        return SensorMap(**{pos: (p or None) for pos, p in zip(SENSOR_POSITIONS, parts)})
    except ValidationError as exc:
        raise ApiError(422, f"sensors: {exc.errors()[0]['msg']}") from None


def check_board(db: Session, workspace_id: str, board_id: str | None) -> str | None:
    """The board an upload names, checked to be the workspace's (422 otherwise)."""
    if not board_id:
        return None
    board = db.get(Board, board_id) if looks_like_id(board_id) else None
    if board is None or board.workspace_id != workspace_id:
        raise ApiError(
            422,
            f"board: {board_id[:64]!r} is not a board of this workspace: choose one of its "
            "boards (GET its boards) or make a new one",
        )
    return board.id


def ingest(
    db: Session,
    blobs: LocalBlobStore,
    src_key: str,
    *,
    workspace_id: str,
    name: str,
    sensors: SensorMap,
    content_sha256: str | None = None,
    board_id: str | None = None,
) -> Recording:
    """Check the file's header, move it under a new recording, queue its decode; commits.

    Raises UserError (-> 422) when the header is not a stereo sound file.
    """
    path = blobs.local_path(src_key)
    info = check_audio(path)
    rec_id = new_id()
    blobs.move(src_key, audio_key(rec_id))
    rec = Recording(
        id=rec_id,
        workspace_id=workspace_id,
        content_sha256=content_sha256,
        name=name[:255],
        size_bytes=blobs.size(audio_key(rec_id)) or 0,
        sample_rate_hz=info.sample_rate_hz,
        channels=info.channels,
        audio_frames=info.frames,
        audio_format=info.format,
        audio_subtype=info.subtype,
        duration_s=info.duration_s,
        sensors=sensors.model_dump(),
        board_id=board_id,
    )
    db.add(rec)
    db.flush()
    queue.enqueue(db, rec_id)
    db.commit()
    log.info(
        "recording %s: %d Hz, %.1f s, queued for decoding",
        rec_id,
        info.sample_rate_hz,
        info.duration_s,
    )
    return rec
