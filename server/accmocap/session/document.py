"""The session document (DESIGN.md section 3): one typed model of everything a session holds,
from which the web's TypeScript types are generated (shared/openapi.json ->
web/src/api/schema.d.ts, re-exported by web/src/session/document.ts).

Rig and bones, the sensor on each bone, the sensors' serials, the mounting calibration per bone
(DESIGN.md section 2 item 2, the exact shape accmocap.mocap.mounting writes and
web/src/mocap/mounting.ts returns), twist keys, the takes with their roles, imported clips,
retiming pairs and comments. A feature that adds to a session adds a field here, raises
DOCUMENT_VERSION and writes the step in accmocap.session.migrate, so stored documents are
upgraded on read (and stored in the new form on the next write).

Every model refuses unknown keys (a typo is a 422 naming the field, never silently dropped) and
NaN or infinity (not JSON numbers). Fields with a default are always present in what the server
answers, so the generated output types have no optional fields.
"""

from __future__ import annotations

from datetime import datetime
from itertools import pairwise
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from accmocap.fields import (
    CleanStr,
    Position,
    SerialStr,
    no_control_chars_but_lines,
)

DOCUMENT_VERSION = 1  # the document format's version (not the session's edit version: its ETag)
MAX_NAME_CHARS = 255
MAX_COMMENT_CHARS = 2000
ROTATION_TOLERANCE = 1e-6  # max |R Rᵀ − I| entry and |det R − 1| of a stored rotation

Vec3 = tuple[float, float, float]  # [x, y, z] in the frame its name says
Mat3 = tuple[Vec3, Vec3, Vec3]  # three rows
Name = Annotated[CleanStr, Field(min_length=1, max_length=MAX_NAME_CHARS)]
Span = tuple[float, float]  # [start, end] in seconds


class DocModel(BaseModel):
    model_config = ConfigDict(
        extra="forbid", allow_inf_nan=False, json_schema_serialization_defaults_required=True
    )


# -- the rig ------------------------------------------------------------------------------
POSE_H_GRAVITY_LIMB: Vec3 = (0.0, 0.0, -1.0)  # accmocap.mocap.mounting's defaults
POSE_V_GRAVITY_LIMB: Vec3 = (1.0, 0.0, 0.0)


class RigBone(DocModel):
    name: Name
    parent: Name | None = None  # a bone earlier in the list; None: a root
    length_m: float = Field(ge=0.0)
    offset_m: Vec3 = (0.0, 0.0, 0.0)  # where it starts, in the parent's limb frame (a root: global)
    # gravity in the limb frame in the mounting calibration's two poses (DESIGN.md 2, item 2):
    # pose H (limb z up) and pose V (bone down; a torso's bone points up: (-1, 0, 0))
    expect_a: Vec3 = POSE_H_GRAVITY_LIMB
    expect_b: Vec3 = POSE_V_GRAVITY_LIMB


class Rig(DocModel):
    template: CleanStr = Field(default="", max_length=64)  # "upper_body", "one_arm", "legs", ...
    root_m: Vec3 = (0.0, 0.0, 1.0)  # the root bone's start, global frame, metres
    bones: list[RigBone] = Field(default_factory=list)

    @model_validator(mode="after")
    def _parents_come_first(self) -> Rig:
        seen: set[str] = set()
        for bone in self.bones:
            if bone.name in seen:
                raise ValueError(f"two bones are named {bone.name!r}: bone names must differ")
            if bone.parent is not None and bone.parent not in seen:
                raise ValueError(
                    f"bone {bone.name!r}: its parent {bone.parent!r} must be a bone listed before it"
                )
            seen.add(bone.name)
        return self


class SensorSerials(DocModel):
    """Which physical sensor (by serial: its range calibration) sits at each position."""

    s1: SerialStr | None = None
    s2: SerialStr | None = None
    s3: SerialStr | None = None
    s4: SerialStr | None = None
    s5: SerialStr | None = None


class SensorAssignment(DocModel):
    position: Position  # which of the board's five sensors sits on the bone


# -- calibrations -------------------------------------------------------------------------
def _rotation(R: Mat3) -> Mat3:
    m = np.asarray(R, dtype=np.float64)
    with np.errstate(all="ignore"):  # huge entries overflow: not a rotation either
        off = max(np.abs(m @ m.T - np.eye(3)).max(), abs(np.linalg.det(m) - 1.0))
    if not off <= ROTATION_TOLERANCE:
        raise ValueError("R_limb_from_sensor is not a rotation (orthonormal rows, determinant 1)")
    return R


class PoseStats(DocModel):
    """One held pose of a mounting calibration (accmocap.mocap.mounting.PoseStats)."""

    mean: Vec3  # mean reading, g, sensor frame
    std_g: float = Field(ge=0.0)  # largest per-axis standard deviation over the pose, g
    magnitude_error_g: float = Field(ge=0.0)  # | |mean| - 1 |, g
    samples: int = Field(ge=0)  # frames


class MountingCalibration(DocModel):
    """R_limb_from_sensor of one bone's sensor and its quality figures: exactly what
    accmocap.mocap.MountingCalibration.to_dict() and web/src/mocap/mounting.ts give."""

    R_limb_from_sensor: Annotated[Mat3, AfterValidator(_rotation)]
    angle_ab_deg: float  # degrees between the two readings before they were made perpendicular
    angle_error_deg: float  # |angle_ab - angle(expect_a, expect_b)|, degrees
    pose_a: PoseStats  # pose H
    pose_b: PoseStats  # pose V
    expect_a: Vec3 = POSE_H_GRAVITY_LIMB
    expect_b: Vec3 = POSE_V_GRAVITY_LIMB
    problems: list[Annotated[str, Field(max_length=1000)]] = Field(default_factory=list)
    position: Position | None = None  # the sensor it was made with
    pose_a_span_s: Span | None = None  # where pose H was held in the calibration take, s
    pose_b_span_s: Span | None = None


# -- takes and twist ----------------------------------------------------------------------
TakeRole = Literal["range_sweep", "mounting_calibration", "motion"]


class Take(DocModel):
    """A recording the session uses, and what for."""

    recording_id: Annotated[CleanStr, Field(min_length=1, max_length=64)]
    role: TakeRole = "motion"


class TwistKey(DocModel):
    """The rotation about the vertical keyed for one joint at one time (DESIGN.md 2, item 3)."""

    bone: Name
    t_s: float  # seconds on the take's clock
    twist_rad: float


# -- imported animation and retiming (DESIGN.md 2, item 6) --------------------------------
TimeMethod = Literal["uniform", "linear", "smooth", "dtw"]


def _monotone(name: str, values: list[float]) -> None:
    if any(b < a for a, b in pairwise(values)):
        raise ValueError(f"{name} must not decrease (a time map is monotone)")


class TimeMap(DocModel):
    """A monotone map from take time to clip time, sampled: take_t[i] -> source_t[i]."""

    take: Annotated[CleanStr, Field(min_length=1, max_length=64)]  # the take's recording id
    method: TimeMethod
    take_t: list[float]  # s on the take's clock
    source_t: list[float]  # s on the clip's clock
    # what the map was drawn from: a hash the page makes of the retiming's inputs (method, pairs,
    # span, the bones compared, the clip joints driving them; web/src/session/retiming.ts
    # warpInputs). A map whose hash is not its retiming's is stale (None: drawn while dtw was
    # still aligning, or by an older page), so the page draws it again (a dtw reruns) instead of
    # inferring it from the method
    inputs: CleanStr | None = Field(default=None, max_length=64)

    @model_validator(mode="after")
    def _sampled_and_monotone(self) -> TimeMap:
        if len(self.take_t) != len(self.source_t):
            raise ValueError("take_t and source_t need as many samples each")
        _monotone("take_t", self.take_t)
        _monotone("source_t", self.source_t)
        return self


class Clip(DocModel):
    """An imported animation (BVH or glTF) and how its joints map onto the session's bones."""

    id: Annotated[CleanStr, Field(min_length=1, max_length=64)]
    name: CleanStr = Field(default="", max_length=MAX_NAME_CHARS)
    format: Literal["bvh", "gltf"]
    fps: float = Field(gt=0.0)  # frames per second of the clip
    frames: int = Field(ge=0)
    duration_s: float = Field(ge=0.0)
    joints: list[Name] = Field(default_factory=list)
    bone_map: dict[str, Name] = Field(default_factory=dict)  # clip joint -> session bone
    time_map: TimeMap | None = None


class TimePair(DocModel):
    take_t: float  # s on the take's clock
    source_t: float  # s on the clip's clock
    pinned: bool = False  # set by hand: a warp must go through it


class SensorPair(DocModel):
    bone: Name
    position: Position


class Retiming(DocModel):
    """The pairs of peaks (take, clip) a warp goes through, and how it is drawn between them."""

    clip: Annotated[CleanStr, Field(min_length=1, max_length=64)]  # a Clip's id
    take: Annotated[CleanStr, Field(min_length=1, max_length=64)]  # a recording id
    pairs: list[TimePair] = Field(default_factory=list)
    method: Literal["linear", "smooth", "dtw"] = "linear"
    sensor_pairs: list[SensorPair] = Field(default_factory=list)  # whose peaks are compared
    # the warp's span on the take's clock, like an NLA strip's start and end: where the clip's
    # first and last frame land (s, the take's clock); None: the take's first / last frame
    start_s: float | None = None
    end_s: float | None = None

    @model_validator(mode="after")
    def _span_forwards(self) -> Retiming:
        if (self.start_s is None) != (self.end_s is None):
            raise ValueError("the warp span needs both its ends, or neither (the whole take)")
        if self.start_s is not None and self.end_s is not None and not self.end_s > self.start_s:
            raise ValueError("the warp span must end after it starts: drag its end to the right")
        return self


# -- review -------------------------------------------------------------------------------
class Comment(DocModel):
    id: Annotated[CleanStr, Field(min_length=1, max_length=64)]
    t_s: float  # where on the take's clock it points, s
    text: Annotated[
        str, Field(max_length=MAX_COMMENT_CHARS), AfterValidator(no_control_chars_but_lines)
    ]
    author: CleanStr | None = Field(default=None, max_length=MAX_NAME_CHARS)
    created_at: datetime


# -- the document -------------------------------------------------------------------------
class SessionDocument(DocModel):
    """The session: what the web edits. A stored document of an older version is upgraded
    (accmocap.session.migrate) before it is validated."""

    version: int = DOCUMENT_VERSION
    name: CleanStr = Field(default="", max_length=MAX_NAME_CHARS)
    demo: bool = False  # made by POST /api/demo
    rig: Rig | None = None  # None: no skeleton chosen yet (the wizard starts with the upper body)
    sensor_assignment: dict[Name, SensorAssignment] = Field(default_factory=dict)  # per bone
    sensor_serials: SensorSerials = Field(default_factory=SensorSerials)
    # the board the session records with (a board id of its workspace): takes added to the
    # session are given it, so they know their serials and the decoder its profile
    board: CleanStr | None = Field(default=None, max_length=64)
    mounting_calibrations: dict[Name, MountingCalibration] = Field(default_factory=dict)
    twist_keys: list[TwistKey] = Field(default_factory=list)
    smoothing_hz: float | None = Field(default=None, ge=0.0)  # playback low-pass; None: default
    # the lowest joint touches the ground (accmocap.mocap.ground); None: where the rig has legs
    ground_contact: bool | None = None
    takes: list[Take] = Field(default_factory=list)
    active_take: CleanStr | None = Field(default=None, max_length=64)  # the recording played
    clips: list[Clip] = Field(default_factory=list)
    retiming: list[Retiming] = Field(default_factory=list)
    comments: list[Comment] = Field(default_factory=list)

    @model_validator(mode="before")
    @classmethod
    def _upgrade(cls, data: Any) -> Any:
        from accmocap.session.migrate import migrate

        return migrate(data) if isinstance(data, dict) else data

    @model_validator(mode="after")
    def _current(self) -> SessionDocument:
        if self.version != DOCUMENT_VERSION:
            raise ValueError(
                f"document version {self.version} is not one this server knows "
                f"(it writes {DOCUMENT_VERSION}): update accmocap"
            )
        return self

    def take_with_role(self, role: TakeRole) -> str | None:
        """The first take of a role (its recording id), or None."""
        return next((t.recording_id for t in self.takes if t.role == role), None)
