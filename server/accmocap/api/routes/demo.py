"""The demo session: on first start the app offers a ready session made from simulator
recordings (fixtures/demo, built by fixtures/make_demo.py), so a new user sees the whole method
work without the board: range calibrations for five demo sensors, the mounting-calibration take
(poses H and V) and a slow arm wave, with the mounting already calibrated.

``GET /api/demo`` says whether the demo is there and whether this is a first start (no session
yet); ``POST /api/demo`` makes a new demo session (every visitor edits their own copy) and
answers its links. The two recordings are ingested once and decoded by the ordinary worker;
later demo sessions reuse them.
"""

from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Response
from pydantic import BaseModel
from sqlalchemy import func, select

from accmocap.api.calibrated import finite_json, latest_calibration
from accmocap.api.deps import BlobsDep, DbDep
from accmocap.api.errors import ApiError
from accmocap.api.ingest import ingest
from accmocap.api.models import SENSOR_POSITIONS, ErrorBody, SensorMap, SessionDocument
from accmocap.api.routes.sessions import SHARED_HEADERS, _add_link
from accmocap.session.document import Take
from accmocap.storage.models import RangeCalibration, Recording, SessionRow, new_id

router = APIRouter(prefix="/demo", tags=["demo"])
# server/accmocap/api/routes/demo.py -> the repository's fixtures/demo; ACCMOCAP_DEMO_DIR overrides
# a demo.json written before the document was typed named the roles so
LEGACY_ROLES = {"calibration": "mounting_calibration", "take": "motion"}
DEFAULT_DEMO_DIR = Path(__file__).resolve().parents[4] / "fixtures" / "demo"


class DemoInfo(BaseModel):
    available: bool
    first_start: bool  # no session exists yet: the app offers the demo up front
    name: str
    description: str


class DemoCreated(BaseModel):
    session_id: str
    edit_token: str
    view_token: str
    recording_ids: list[str]  # the mounting-calibration take, then the wave (the motion take)


def demo_dir() -> Path:
    return Path(os.environ.get("ACCMOCAP_DEMO_DIR") or DEFAULT_DEMO_DIR)


@lru_cache(maxsize=4)
def _load(folder: str) -> dict[str, Any] | None:
    path = Path(folder) / "demo.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text())


def _demo() -> dict[str, Any]:
    data = _load(str(demo_dir()))
    if data is None:
        raise ApiError(
            404,
            f"the demo is not installed ({demo_dir()} has no demo.json): "
            "run `.venv/bin/python fixtures/make_demo.py`",
        )
    return data


@router.get("", response_model=DemoInfo)
def read_demo(db: DbDep) -> DemoInfo:
    """Whether the demo can be made, and whether this server has no session yet."""
    data = _load(str(demo_dir()))
    sessions = db.scalar(select(func.count()).select_from(SessionRow)) or 0
    return DemoInfo(
        available=data is not None,
        first_start=sessions == 0,
        name=(data or {}).get("document", {}).get("name", ""),
        description="Simulated recordings: the mounting calibration (poses H and V), then a "
        "slow arm wave, with five sensors on torso, right arm and left upper arm.",
    )


def _recording(db, blobs, folder: Path, spec: dict, sensors: SensorMap) -> Recording:
    source = folder / spec["file"]
    size = source.stat().st_size
    existing = db.scalars(
        select(Recording)
        .where(Recording.name == spec["name"], Recording.size_bytes == size)
        .order_by(Recording.created_at)
        .limit(1)
    ).first()
    if existing is not None:
        return existing
    key = f"demo-incoming/{new_id()}.wav"
    blobs.put_file(key, source)
    return ingest(db, blobs, key, name=spec["name"], sensors=sensors)


@router.post(
    "",
    status_code=201,
    response_model=DemoCreated,
    responses={404: {"model": ErrorBody, "description": "the demo is not installed"}},
)
def create_demo(db: DbDep, blobs: BlobsDep, response: Response) -> DemoCreated:
    """A new demo session (edit and view links); its recordings decode in the background."""
    data = _demo()
    folder = demo_dir()
    serials = data["serials"]
    for serial, sensor in zip(serials, data["range_calibration"]["sensors"], strict=True):
        if latest_calibration(db, serial) is None:
            cal = {k: v for k, v in sensor.items() if k != "index"}
            db.add(
                RangeCalibration(
                    serial=serial,
                    method=data["range_calibration"].get("method", "ellipsoid"),
                    calibration=finite_json(cal),
                )
            )
    db.commit()
    sensors = SensorMap(**dict(zip(SENSOR_POSITIONS, serials, strict=True)))
    recs = [_recording(db, blobs, folder, spec, sensors) for spec in data["recordings"]]
    document = SessionDocument.model_validate(data["document"])  # demo.json may be older
    document.takes = [
        Take(recording_id=rec.id, role=LEGACY_ROLES.get(spec["role"], spec["role"]))
        for spec, rec in zip(data["recordings"], recs, strict=True)
    ]
    document.active_take = document.take_with_role("motion")
    row = SessionRow(document=document.model_dump(mode="json"), version=1)
    db.add(row)
    db.flush()
    _, edit_token = _add_link(db, row.id, "edit", "demo")
    _, view_token = _add_link(db, row.id, "view", "")
    db.commit()
    response.headers.update(SHARED_HEADERS)
    return DemoCreated(
        session_id=row.id,
        edit_token=edit_token,
        view_token=view_token,
        recording_ids=[r.id for r in recs],
    )
