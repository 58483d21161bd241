"""The database tables (the "table" rung of the model ladder; the API's pydantic models in
accmocap/api/models.py are the Create/Update/Public rungs).

Times of day are UTC; a job's lease is a unix time in seconds (a float compares the same way
in SQLite and PostgreSQL and needs no time-zone handling).
"""

from __future__ import annotations

import re
import secrets
from datetime import UTC, datetime
from typing import Any, ClassVar

from sqlalchemy import JSON, BigInteger, DateTime, Float, ForeignKey, Index, Integer, String, Text
from sqlalchemy.engine import Dialect
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column
from sqlalchemy.types import TypeDecorator


def utcnow() -> datetime:
    return datetime.now(UTC)


def new_id() -> str:
    """A public identifier: 128 random bits, 32 hex digits (unguessable, URL-safe)."""
    return secrets.token_hex(16)


_ID = re.compile(r"[0-9a-f]{32}")


def looks_like_id(text: str) -> bool:
    """True for what new_id() makes; anything else cannot name a row (404 without a query)."""
    return _ID.fullmatch(text) is not None


class UTCDateTime(TypeDecorator):
    """A time zone aware UTC datetime on every backend (SQLite stores it naive)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        if value.tzinfo is None:
            value = value.replace(tzinfo=UTC)
        value = value.astimezone(UTC)
        return value.replace(tzinfo=None) if dialect.name == "sqlite" else value

    def process_result_value(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


class Base(DeclarativeBase):
    type_annotation_map: ClassVar[dict] = {datetime: UTCDateTime, dict[str, Any]: JSON}


class Workspace(Base):
    """Who may reach a set of recordings, uploads, range calibrations and sessions: whoever
    holds the workspace's token (only its SHA-256 is stored). ``kind`` is "user" (made by a
    browser or the CLI), "legacy" (the rows from before workspaces; its token is minted on the
    first start after the migration) or "demo" (the server's own: no token at all)."""

    __tablename__ = "workspaces"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    name: Mapped[str] = mapped_column(String(255), default="")
    kind: Mapped[str] = mapped_column(String(16), default="user")
    token_hash: Mapped[str | None] = mapped_column(String(64), unique=True, default=None)


def _workspace_fk() -> Mapped[str]:
    return mapped_column(String(32), ForeignKey("workspaces.id", ondelete="CASCADE"), index=True)


class Recording(Base):
    __tablename__ = "recordings"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    workspace_id: Mapped[str] = _workspace_fk()
    content_sha256: Mapped[str | None] = mapped_column(String(64), default=None)
    created_at: Mapped[datetime] = mapped_column(default=utcnow, index=True)
    name: Mapped[str] = mapped_column(String(255), default="")
    size_bytes: Mapped[int] = mapped_column(BigInteger)  # bytes of the audio file
    sample_rate_hz: Mapped[int] = mapped_column(Integer)
    channels: Mapped[int] = mapped_column(Integer)
    audio_frames: Mapped[int] = mapped_column(BigInteger)  # samples per channel
    audio_format: Mapped[str] = mapped_column(String(32))  # e.g. "WAV"
    audio_subtype: Mapped[str] = mapped_column(String(32))  # e.g. "PCM_16", "FLOAT"
    duration_s: Mapped[float] = mapped_column(Float)
    # Sensor position ("s1".."s5") -> the physical sensor's serial, for calibrated frames.
    sensors: Mapped[dict[str, Any]] = mapped_column(default=dict)
    report: Mapped[dict[str, Any] | None] = mapped_column(default=None)  # the decoder's report
    frame_count: Mapped[int | None] = mapped_column(Integer, default=None)
    # the board it was recorded with: its serials where ``sensors`` names none, its profile for
    # the decoder (issue 12 item 1, issue 9 item 3)
    board_id: Mapped[str | None] = mapped_column(
        String(32), ForeignKey("boards.id", ondelete="SET NULL"), index=True, default=None
    )


class Job(Base):
    """A decode job: queued -> decoding -> done | failed (DESIGN.md section 3)."""

    __tablename__ = "jobs"
    __table_args__ = (Index("ix_jobs_claim", "status", "lease_expires_at"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    recording_id: Mapped[str] = mapped_column(
        String(32), ForeignKey("recordings.id", ondelete="CASCADE"), index=True
    )
    status: Mapped[str] = mapped_column(String(16), default="queued")
    progress: Mapped[float] = mapped_column(Float, default=0.0)  # 0..1
    error: Mapped[str | None] = mapped_column(Text, default=None)  # one line for a person
    attempts: Mapped[int] = mapped_column(Integer, default=0)  # claims so far
    worker_id: Mapped[str | None] = mapped_column(String(128), default=None)
    lease_token: Mapped[str | None] = mapped_column(String(32), default=None)
    lease_expires_at: Mapped[float | None] = mapped_column(Float, default=None)  # unix s
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    started_at: Mapped[datetime | None] = mapped_column(default=None)
    finished_at: Mapped[datetime | None] = mapped_column(default=None)


class Upload(Base):
    """A tus upload in progress; its bytes are the blob ``uploads/<id>``."""

    __tablename__ = "uploads"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    workspace_id: Mapped[str] = _workspace_fk()
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    # the last PATCH that moved the offset: expiry counts from here, not from creation
    updated_at: Mapped[datetime] = mapped_column(default=utcnow)
    length: Mapped[int | None] = mapped_column(BigInteger, default=None)  # None: deferred
    offset: Mapped[int] = mapped_column(BigInteger, default=0)
    upload_metadata: Mapped[dict[str, Any]] = mapped_column(default=dict)
    status: Mapped[str] = mapped_column(String(16), default="uploading")  # complete, failed
    error: Mapped[str | None] = mapped_column(Text, default=None)
    recording_id: Mapped[str | None] = mapped_column(String(32), default=None)


class RangeCalibration(Base):
    """One range calibration of one physical sensor (DESIGN.md section 2.1); the newest wins.
    A serial is a name within a workspace: two workspaces' "A17" are different sensors."""

    __tablename__ = "range_calibrations"
    __table_args__ = (Index("ix_range_calibrations_ws_serial", "workspace_id", "serial"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    workspace_id: Mapped[str] = _workspace_fk()
    serial: Mapped[str] = mapped_column(String(64), index=True)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    method: Mapped[str] = mapped_column(String(32))
    calibration: Mapped[dict[str, Any]] = mapped_column()  # RangeCalibration.to_dict()
    source_recording_id: Mapped[str | None] = mapped_column(
        String(32), ForeignKey("recordings.id", ondelete="SET NULL"), default=None
    )


class BoardProfileRow(Base):
    """A board profile (accmocap.board_profile, shared/boards): the voltages of one build, kept
    beside the range calibrations of its sensors. Stored as the profile's JSON; never changed
    (a new profile is a new row)."""

    __tablename__ = "board_profiles"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    workspace_id: Mapped[str] = _workspace_fk()
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    name: Mapped[str] = mapped_column(String(80))
    profile: Mapped[dict[str, Any]] = mapped_column()  # BoardProfile.to_dict()


class Board(Base):
    """A board as its owner knows it: a name, the serials of its five sensors (positions s1..s5;
    their range calibrations are found through the serials) and optionally the profile of its
    build (a BoardProfileRow). Recordings made with it know their serials from it."""

    __tablename__ = "boards"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    workspace_id: Mapped[str] = _workspace_fk()
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow)
    name: Mapped[str] = mapped_column(String(80))
    sensors: Mapped[dict[str, Any]] = mapped_column(default=dict)  # "s1".."s5" -> serial
    profile_id: Mapped[str | None] = mapped_column(
        String(32), ForeignKey("board_profiles.id", ondelete="SET NULL"), default=None
    )


class SessionRow(Base):
    """A capture session: one JSON document with a version for optimistic concurrency."""

    __tablename__ = "sessions"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    workspace_id: Mapped[str] = _workspace_fk()
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow)
    version: Mapped[int] = mapped_column(Integer, default=1)
    document: Mapped[dict[str, Any]] = mapped_column()


class SessionLink(Base):
    """A share link: the token is never stored, only its SHA-256."""

    __tablename__ = "session_links"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    session_id: Mapped[str] = mapped_column(
        String(32), ForeignKey("sessions.id", ondelete="CASCADE"), index=True
    )
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    access: Mapped[str] = mapped_column(String(8))  # "edit" or "view"
    label: Mapped[str] = mapped_column(String(255), default="")
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    revoked_at: Mapped[datetime | None] = mapped_column(default=None)
