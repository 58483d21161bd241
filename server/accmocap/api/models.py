"""The API's pydantic models, in the template's ladder: Base -> Create/Update -> Public.
(The table rung is accmocap/storage/models.py.)"""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

from accmocap.board_profile import BoardProfile
from accmocap.fields import (  # noqa: F401  (re-exported: routers import them from here)
    SENSOR_POSITIONS,
    CleanStr,
    SensorMap,
    SerialStr,
    check_serial,
    no_control_chars,
    no_control_chars_but_lines,
)
from accmocap.session.document import (
    MAX_COMMENT_CHARS,
    MAX_NAME_CHARS,
    Clip,
    Comment,
    SessionDocument,
)

JobStatus = Literal["queued", "decoding", "done", "failed"]
Access = Literal["edit", "view"]


class ErrorBody(BaseModel):
    detail: str


class Health(BaseModel):
    status: Literal["ok"]
    version: str
    database: str  # "sqlite" or "postgresql"
    queued_jobs: int


# -- recordings ---------------------------------------------------------------------------
class RecordingBase(BaseModel):
    name: CleanStr = Field(default="", max_length=255)
    # the serial at each position: the recording's own where it names one, else its board's
    sensors: SensorMap = Field(default_factory=SensorMap)
    board_id: str | None = None  # the board it was recorded with


class RecordingUpdate(BaseModel):
    """Rename, set the board (``board_id``; null: none) or the recording's own serials (they
    override the board's at the positions they name)."""

    model_config = ConfigDict(extra="forbid")
    name: CleanStr | None = Field(default=None, max_length=255)
    sensors: SensorMap | None = None
    board_id: CleanStr | None = Field(default=None, max_length=64)


class RecordingRename(BaseModel):
    """A new name for a recording, through a session's edit link (its board is set with
    RecordingBoard; its own serials stay the workspace's to set)."""

    model_config = ConfigDict(extra="forbid")
    name: CleanStr = Field(min_length=1, max_length=255)


class RecordingBoard(BaseModel):
    """The board a recording was made with (null: none), set through a session's edit link."""

    model_config = ConfigDict(extra="forbid")
    board_id: CleanStr | None = Field(max_length=64)


class RecordingPublic(RecordingBase):
    id: str
    created_at: datetime
    size_bytes: int  # bytes of the audio file
    sample_rate_hz: int
    channels: int
    audio_frames: int  # samples per channel
    audio_format: str
    audio_subtype: str
    duration_s: float
    status: JobStatus
    progress: float  # 0..1
    error: str | None  # why decoding failed, for a person
    attempts: int  # times a worker took the decode job
    # beside a queued or running job, what it is for ("decoding again with the board's new
    # profile"); None for a first decode
    note: str | None = None
    frame_count: int | None  # decoded frames (one per cycle), once done
    report: dict[str, Any] | None  # the decoder's report, once done


class RecordingList(BaseModel):
    items: list[RecordingPublic]
    count: int


class JobEvent(BaseModel):
    status: JobStatus
    progress: float
    error: str | None
    note: str | None = None  # as RecordingPublic.note


# -- uploads (tus) ------------------------------------------------------------------------
class UploadPublic(BaseModel):
    id: str
    offset: int
    length: int | None
    status: Literal["uploading", "complete", "failed"]
    error: str | None
    recording_id: str | None


# -- range calibrations -------------------------------------------------------------------
# -- board profiles -----------------------------------------------------------------------
class BoardProfilePublic(BaseModel):
    """A stored board profile (shared/boards/board.schema.json) and where it is."""

    id: str
    created_at: datetime
    profile: BoardProfile


class BoardProfileList(BaseModel):
    items: list[BoardProfilePublic]


# -- boards -------------------------------------------------------------------------------
BoardName = Annotated[CleanStr, Field(min_length=1, max_length=80)]


class BoardCreate(BaseModel):
    """A board: its name, its five sensors' serials and (optionally) its build's profile,
    given inline (stored as a new board profile) or as the id of a stored one."""

    model_config = ConfigDict(extra="forbid")
    name: BoardName
    sensors: SensorMap = Field(default_factory=SensorMap)
    profile: BoardProfile | None = None
    profile_id: CleanStr | None = Field(default=None, max_length=64)


class BoardUpdate(BaseModel):
    """What to change; a field left out stays. ``profile: null`` (or ``profile_id: null``)
    takes the profile off the board."""

    model_config = ConfigDict(extra="forbid")
    name: BoardName | None = None
    sensors: SensorMap | None = None
    profile: BoardProfile | None = None
    profile_id: CleanStr | None = Field(default=None, max_length=64)


class BoardSensor(BaseModel):
    """One position of a board: its serial and that sensor's newest range calibration."""

    position: Literal["s1", "s2", "s3", "s4", "s5"]
    serial: str | None
    range_calibration_id: int | None
    calibrated_at: datetime | None


class BoardPublic(BaseModel):
    id: str
    name: str
    created_at: datetime
    updated_at: datetime
    sensors: SensorMap
    profile_id: str | None
    profile: BoardProfile | None
    positions: list[BoardSensor]  # s1..s5
    recordings: int  # recordings made with it


class BoardList(BaseModel):
    items: list[BoardPublic]  # by name


class RangeCalibrationCreate(BaseModel):
    """Either compute from a decoded sweep recording, or post a calibration as it is."""

    model_config = ConfigDict(extra="forbid")
    recording_id: CleanStr | None = Field(default=None, max_length=64)
    position: Literal["s1", "s2", "s3", "s4", "s5"] | None = None  # default: from the map
    method: CleanStr = Field(default="ellipsoid", max_length=32)
    calibration: dict[str, Any] | None = None  # RangeCalibration.to_dict()


class RangeCalibrationsFromRecording(BaseModel):
    """Calibrate every sensor of a decoded sweep at once: each position with a serial in the
    recording's sensor map gets a new range calibration."""

    model_config = ConfigDict(extra="forbid")
    recording_id: CleanStr = Field(max_length=64)
    method: CleanStr = Field(default="ellipsoid", max_length=32)


class RangeCalibrationPublic(BaseModel):
    id: int
    serial: str
    created_at: datetime
    method: str
    calibration: dict[str, Any]
    source_recording_id: str | None


class RangeCalibrationList(BaseModel):
    items: list[RangeCalibrationPublic]


class RangeCalibrationHistory(BaseModel):
    serial: str
    items: list[RangeCalibrationPublic]  # newest first


class SensorPublic(BaseModel):
    serial: str
    calibrations: int
    latest_at: datetime


# -- sessions -----------------------------------------------------------------------------
class SessionCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    document: SessionDocument = Field(default_factory=SessionDocument)


class SessionUpdate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    document: SessionDocument


class LinkCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    access: Access = "view"
    label: CleanStr = Field(default="", max_length=255)


class LinkPublic(BaseModel):
    id: str
    access: Access
    label: str
    created_at: datetime
    revoked_at: datetime | None


class LinkCreated(LinkPublic):
    token: str  # shown once; only its hash is kept


class SessionCreated(BaseModel):
    id: str
    version: int
    edit_token: str
    view_token: str
    edit_link_id: str
    view_link_id: str


class SessionSummary(BaseModel):
    """A session in its workspace's list: enough to find it again and open it."""

    id: str
    name: str
    takes: int
    demo: bool
    board: str | None
    created_at: datetime
    updated_at: datetime  # the last change
    # the workspace's own edit link to it (the workspace holder owns it); None once that link
    # was revoked, until the owner asks for a new one (POST .../sessions/{id}/edit-link)
    edit_token: str | None


class SessionSummaryList(BaseModel):
    items: list[SessionSummary]  # the last changed first


class SessionRename(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: CleanStr = Field(max_length=MAX_NAME_CHARS)


class SessionPublic(BaseModel):
    id: str
    access: Access
    version: int
    created_at: datetime
    updated_at: datetime
    document: SessionDocument
    links: list[LinkPublic] | None  # edit access only
    # edit access only: the id (not a token: it opens nothing) of the session's workspace, so a
    # page can tell whether the browser's own workspace is it (the wizard offers the board's
    # sweeps of other sessions only then: an edit link reaches this session's takes alone)
    workspace_id: str | None = None


class LinkList(BaseModel):
    items: list[LinkPublic]


# -- imported clips (issue 13) -------------------------------------------------------------
class ClipCreated(BaseModel):
    clip: Clip
    version: int  # the session's version with the clip in it (also the ETag)


class ClipKeysPublic(BaseModel):
    """A clip's keys for playback: per frame and joint, W_j (the joint's world rotation from its
    rest pose, global frame, z up) as x, y, z, w; rest_dir_m[j] the joint's bone at rest. A
    session bone mapped to joint j plays W_j(t) . rest_limb_frame(rest_dir_m[j])."""

    clip: Clip
    parents: list[int]
    rest_dir_m: list[list[float]]
    quat_xyzw: list[float]  # frames * joints * 4


# -- comments (accmocap.api.routes.comments) ----------------------------------------------
MAX_COMMENTS = 2000  # per session: a busy review, still a small document


class CommentCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    t_s: float = Field(ge=0, le=48 * 3600, allow_inf_nan=False)  # on the take's clock, s
    text: Annotated[
        str,
        Field(min_length=1, max_length=MAX_COMMENT_CHARS),
        AfterValidator(no_control_chars_but_lines),
    ]
    author: CleanStr | None = Field(default=None, max_length=MAX_NAME_CHARS)


class CommentList(BaseModel):
    items: list[Comment]  # by time on the take
