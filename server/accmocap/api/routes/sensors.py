"""Range calibrations per physical sensor (DESIGN.md section 2.1), kept with their history.

They belong to a workspace (``/api/w/{workspace_token}/sensors``): a serial is a name within
it. A session's links read them (``/api/s/{token}/sensors/{serial}/range-calibration``: the
session's workspace, then the demo's), and an edit link may add one computed from a recording
the session uses (the calibration wizard).
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Response
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from accmocap.api import queries
from accmocap.api.calibrated import load_range_calibration
from accmocap.api.deps import (
    SHARED_HEADERS,
    BlobsDep,
    DbDep,
    EditLink,
    ReadDbDep,
    ReadViewLink,
    Workspace,
)
from accmocap.api.errors import ApiError
from accmocap.api.models import (
    SENSOR_POSITIONS,
    ErrorBody,
    RangeCalibrationCreate,
    RangeCalibrationHistory,
    RangeCalibrationList,
    RangeCalibrationPublic,
    RangeCalibrationsFromRecording,
    SensorPublic,
    check_serial,
)
from accmocap.jsonsafe import to_json
from accmocap.storage.blobs import LocalBlobStore, frames_npz_key
from accmocap.storage.frames import load_frames_npz
from accmocap.storage.models import RangeCalibration, Recording, UTCDateTime

router = APIRouter(prefix="/w/{workspace_token}/sensors", tags=["sensors"])
session_router = APIRouter(prefix="/s/{token}/sensors", tags=["sessions"])
MAX_SERIAL_CHARS = 64
ERRORS = {
    404: {"model": ErrorBody, "description": "no calibration for this sensor"},
    409: {"model": ErrorBody, "description": "the recording is not decoded"},
    422: {"model": ErrorBody, "description": "bad input, or the sweep covers too little"},
}


def _check_serial(serial: str) -> str:
    if len(serial) > MAX_SERIAL_CHARS:
        raise ApiError(422, f"a sensor serial has 1 to {MAX_SERIAL_CHARS} characters")
    try:
        return check_serial(serial)
    except ValueError as exc:
        raise ApiError(422, f"serial: {exc}") from None


def _public(row: RangeCalibration) -> RangeCalibrationPublic:
    return RangeCalibrationPublic(
        id=row.id,
        serial=row.serial,
        created_at=row.created_at,
        method=row.method,
        calibration=row.calibration,
        source_recording_id=row.source_recording_id,
    )


@router.get("", response_model=list[SensorPublic])
def list_sensors(workspace: Workspace, db: ReadDbDep) -> list[SensorPublic]:
    """Every sensor of the workspace that has a range calibration."""
    rows = db.execute(
        select(
            RangeCalibration.serial,
            func.count(RangeCalibration.id),
            func.max(RangeCalibration.created_at),
        )
        .where(RangeCalibration.workspace_id == workspace.id)
        .group_by(RangeCalibration.serial)
        .order_by(RangeCalibration.serial)
    ).all()
    fix = UTCDateTime().process_result_value
    return [
        SensorPublic(serial=s, calibrations=n, latest_at=fix(t, db.get_bind().dialect))
        for s, n, t in rows
    ]


@router.post(
    "/range-calibrations",
    status_code=201,
    response_model=RangeCalibrationList,
    responses=ERRORS,
)
def create_range_calibrations_from_recording(
    body: RangeCalibrationsFromRecording, workspace: Workspace, db: DbDep, blobs: BlobsDep
) -> RangeCalibrationList:
    """One sweep, every sensor: a new range calibration for each serial in the recording's
    sensor map (positions without a serial are left out)."""
    rec = queries.recording_in(db, [workspace.id], body.recording_id)
    queries.require_done(db, rec, "the recording's events")
    serials = queries.recording_sensors(db, rec)
    held = [(k, p, serials.get(p)) for k, p in enumerate(SENSOR_POSITIONS)]
    held = [(k, p, serial) for k, p, serial in held if serial]
    if not held:
        raise ApiError(
            422,
            "this sweep has no sensor serials, so its calibrations would belong to no sensor: "
            "give it its board first (the recording's board_id), with the board's serials",
        )
    t_s, values, flags = load_frames_npz(blobs.local_path(frames_npz_key(rec.id)))
    rows = []
    for k, _position, serial in held:
        data, method = compute_range_calibration(t_s, values, flags, rec.report, k, body.method)
        row = RangeCalibration(
            workspace_id=workspace.id,
            serial=serial,
            method=method,
            calibration=to_json(data),
            source_recording_id=rec.id,
        )
        db.add(row)
        rows.append(row)
    db.commit()  # all or none: a sweep that fails one sensor stores nothing
    return RangeCalibrationList(items=[_public(r) for r in rows])


@router.get("/{serial}/range-calibration", response_model=RangeCalibrationPublic, responses=ERRORS)
def read_range_calibration(
    serial: str, workspace: Workspace, db: ReadDbDep
) -> RangeCalibrationPublic:
    """The sensor's newest range calibration (the one calibrated frames use)."""
    row = queries.latest_calibration(db, workspace.id, _check_serial(serial))
    if row is None:
        raise ApiError(
            404,
            f"sensor {serial} has no range calibration: record a slow sweep through all "
            "orientations and POST it here",
        )
    return _public(row)


@router.get(
    "/{serial}/range-calibration/history",
    response_model=RangeCalibrationHistory,
    responses=ERRORS,
)
def range_calibration_history(
    serial: str, workspace: Workspace, db: ReadDbDep
) -> RangeCalibrationHistory:
    """All of the sensor's range calibrations, newest first."""
    rows = db.scalars(
        select(RangeCalibration)
        .where(
            RangeCalibration.workspace_id == workspace.id,
            RangeCalibration.serial == _check_serial(serial),
        )
        .order_by(RangeCalibration.created_at.desc(), RangeCalibration.id.desc())
    ).all()
    return RangeCalibrationHistory(serial=serial, items=[_public(r) for r in rows])


@router.post(
    "/{serial}/range-calibration",
    status_code=201,
    response_model=RangeCalibrationPublic,
    responses=ERRORS,
)
def create_range_calibration(
    workspace_token: str,
    serial: str,
    body: RangeCalibrationCreate,
    workspace: Workspace,
    db: DbDep,
    blobs: BlobsDep,
    response: Response,
) -> RangeCalibrationPublic:
    """A new range calibration: computed from a decoded sweep recording (``recording_id``,
    the sensor's ``position`` in it, ``method``) or posted as it is (``calibration``)."""
    _check_serial(serial)
    if (body.recording_id is None) == (body.calibration is None):
        raise ApiError(422, "send either recording_id (to compute) or calibration (to store)")
    if body.calibration is not None:
        cal = load_range_calibration(body.calibration)  # refuses a malformed one
        data, method, source = cal.to_dict(), body.method, None
        if body.calibration.get("data_polarity") in ("normal", "inverted"):
            data["data_polarity"] = body.calibration["data_polarity"]
    else:
        rec = queries.recording_in(db, [workspace.id], body.recording_id)
        data, method = _from_recording(db, blobs, rec, serial, body)
        source = rec.id
    row = _store(db, workspace.id, serial, method, data, source)
    response.headers["Location"] = f"/api/w/{workspace_token}/sensors/{serial}/range-calibration"
    return _public(row)


def _store(
    db: Session, workspace_id: str, serial: str, method: str, data: dict, source: str | None
) -> RangeCalibration:
    row = RangeCalibration(
        workspace_id=workspace_id,
        serial=serial,
        method=method,
        calibration=to_json(data),
        source_recording_id=source,
    )
    db.add(row)
    db.commit()
    return row


def _from_recording(
    db: Session,
    blobs: LocalBlobStore,
    rec: Recording,
    serial: str,
    body: RangeCalibrationCreate,
) -> tuple[dict, str]:
    queries.require_done(db, rec, "the recording's events")
    position = body.position
    if position is None:
        serials = queries.recording_sensors(db, rec)
        held = [p for p in SENSOR_POSITIONS if serials.get(p) == serial]
        if len(held) != 1:
            raise ApiError(
                422,
                f"say which position sensor {serial} had in recording {rec.id} "
                '("position": "s1".."s5"), or set it in the recording\'s sensor map',
            )
        position = held[0]
    k = SENSOR_POSITIONS.index(position)
    t_s, values, flags = load_frames_npz(blobs.local_path(frames_npz_key(rec.id)))
    return compute_range_calibration(t_s, values, flags, rec.report, k, body.method)


# -- a session's view ---------------------------------------------------------------------
@session_router.get(
    "/{serial}/range-calibration", response_model=RangeCalibrationPublic, responses=ERRORS
)
def read_session_range_calibration(
    serial: str, linked: ReadViewLink, db: ReadDbDep, response: Response
) -> RangeCalibrationPublic:
    """The sensor's newest range calibration in the session's workspace (or the demo's)."""
    response.headers.update(SHARED_HEADERS)
    serial = _check_serial(serial)
    for workspace_id in queries.session_workspaces(db, linked.session):
        row = queries.latest_calibration(db, workspace_id, serial)
        if row is not None:
            return _public(row)
    raise ApiError(404, f"sensor {serial} has no range calibration yet", SHARED_HEADERS)


@session_router.post(
    "/{serial}/range-calibration",
    status_code=201,
    response_model=RangeCalibrationPublic,
    responses={**ERRORS, 403: {"model": ErrorBody, "description": "a view link"}},
)
def create_session_range_calibration(
    serial: str,
    body: RangeCalibrationCreate,
    linked: EditLink,
    db: DbDep,
    blobs: BlobsDep,
    response: Response,
) -> RangeCalibrationPublic:
    """The calibration wizard: a range calibration computed from a sweep the session uses,
    stored in the session's workspace (an edit link cannot post one as it is)."""
    response.headers.update(SHARED_HEADERS)
    _check_serial(serial)
    if body.recording_id is None or body.calibration is not None:
        raise ApiError(422, "send recording_id: a session's link computes from its own sweep")
    rec = queries.session_recording(db, linked.session, body.recording_id)
    data, method = _from_recording(db, blobs, rec, serial, body)
    row = _store(db, linked.session.workspace_id, serial, method, data, rec.id)
    return _public(row)


def compute_range_calibration(
    t_s: Any,
    values: Any,
    flags: Any,
    report: dict | None,
    sensor_index: int,
    method: str,
) -> tuple[dict, str]:
    """Fit one sensor's range from a decoded sweep (DESIGN.md section 2.1).

    accmocap.mocap.range_cal calibrates the board's five positions at once and refuses a sweep
    in which any of them turned too little; one serial needs only its own position, so the
    fit sees that position's three columns in all five places and keeps the first."""
    import numpy as np

    from accmocap.decode import DecodeResult
    from accmocap.mocap.range_cal import calibrate_range

    own = values[:, 3 * sensor_index : 3 * sensor_index + 3]
    result = DecodeResult(
        t_s=t_s, values=np.tile(own, (1, 5)), flags=flags, report=dict(report or {})
    )
    cal = calibrate_range(result, method=method)
    data = cal.sensors[0].to_dict()
    data["source"] = {**cal.source, "position": f"s{sensor_index + 1}"}
    if cal.data_polarity:  # the polarity the sweep was decoded with (issue 9)
        data["data_polarity"] = cal.data_polarity
    return data, cal.method
