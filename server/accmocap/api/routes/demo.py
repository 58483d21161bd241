"""The demo session: on first start the app offers a ready session made from simulator
recordings (fixtures/demo, built by fixtures/make_demo.py), so a new user sees the whole method
work without the board: range calibrations for five demo sensors, the mounting-calibration take
(poses H and V) and a slow arm wave, with the mounting already calibrated.

``GET /api/w/{workspace_token}/demo`` says whether the demo is there and whether this is the
workspace's first start (no session yet); ``POST`` there (a JSON body, so only the app's own
script can send it, never a cross-site form) makes a new demo session in the workspace (every
visitor edits their own copy) and answers its links.

The demo's recordings and range calibrations belong to the server: they live in its demo
workspace, which has no token, so nobody can add to it or change it. The recordings are
ingested once, found again by the SHA-256 of their content (a look-alike upload elsewhere is
never taken for them), and decoded by the ordinary worker; a session's links reach them
because its document names them.
"""

from __future__ import annotations

import hashlib
import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Request, Response
from pydantic import BaseModel, ConfigDict
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from accmocap.api import queries
from accmocap.api.deps import SHARED_HEADERS, BlobsDep, DbDep, ReadDbDep, SettingsDep, Workspace
from accmocap.api.errors import ApiError
from accmocap.api.ingest import ingest
from accmocap.api.models import SENSOR_POSITIONS, ErrorBody, SensorMap, SessionDocument
from accmocap.api.openapi_links import session_links
from accmocap.api.tus import media_type
from accmocap.jsonsafe import to_json
from accmocap.session.document import Take
from accmocap.storage.blobs import LocalBlobStore
from accmocap.storage.models import RangeCalibration, Recording, SessionRow, new_id

router = APIRouter(prefix="/w/{workspace_token}/demo", tags=["demo"])
# server/accmocap/api/routes/demo.py -> the repository's fixtures/demo; ACCMOCAP_DEMO_DIR overrides
# a demo.json written before the document was typed named the roles so
LEGACY_ROLES = {"calibration": "mounting_calibration", "take": "motion"}
DEFAULT_DEMO_DIR = Path(__file__).resolve().parents[4] / "fixtures" / "demo"


class DemoInfo(BaseModel):
    available: bool
    first_start: bool  # no session exists yet: the app offers the demo up front
    name: str
    description: str


class DemoCreate(BaseModel):
    """The body of POST (``{}``): being JSON, it cannot come from a cross-site form."""

    model_config = ConfigDict(extra="forbid")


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
def read_demo(workspace: Workspace, db: ReadDbDep) -> DemoInfo:
    """Whether the demo can be made, and whether this workspace has no session yet."""
    data = _load(str(demo_dir()))
    sessions = (
        db.scalar(
            select(func.count())
            .select_from(SessionRow)
            .where(SessionRow.workspace_id == workspace.id)
        )
        or 0
    )
    return DemoInfo(
        available=data is not None,
        first_start=sessions == 0,
        name=(data or {}).get("document", {}).get("name", ""),
        description="Simulated recordings: the mounting calibration (poses H and V), then a "
        "slow arm wave, with five sensors on torso, right arm and left upper arm.",
    )


@lru_cache(maxsize=16)
def _sha256(path: str, size: int, mtime_ns: int) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _recording(
    db: Session,
    blobs: LocalBlobStore,
    demo_ws: str,
    folder: Path,
    spec: dict,
    sensors: SensorMap,
) -> Recording:
    source = folder / spec["file"]
    st = source.stat()
    content = _sha256(str(source), st.st_size, st.st_mtime_ns)
    existing = db.scalars(
        select(Recording)
        .where(Recording.workspace_id == demo_ws, Recording.content_sha256 == content)
        .order_by(Recording.created_at)
        .limit(1)
    ).first()
    if existing is not None:
        return existing
    key = f"demo-incoming/{new_id()}.wav"
    blobs.put_file(key, source)
    return ingest(
        db,
        blobs,
        key,
        workspace_id=demo_ws,
        name=spec["name"],
        sensors=sensors,
        content_sha256=content,
    )


@router.post(
    "",
    status_code=201,
    response_model=DemoCreated,
    responses={
        201: {"links": session_links("edit_token", "view_token")},
        404: {"model": ErrorBody, "description": "the demo is not installed"},
        415: {"model": ErrorBody, "description": "not a JSON request"},
    },
)
def create_demo(
    body: DemoCreate,
    request: Request,
    workspace: Workspace,
    settings: SettingsDep,
    db: DbDep,
    blobs: BlobsDep,
    response: Response,
) -> DemoCreated:
    """A new demo session in the workspace (edit and view links); its recordings decode in
    the background. Send ``{}`` as JSON."""
    if media_type(request) != "application/json":
        raise ApiError(415, "send the request as JSON (Content-Type: application/json, body {})")
    data = _demo()
    folder = demo_dir()
    queries.check_session_quota(db, settings, workspace.id)
    demo_ws = queries.demo_workspace(db).id
    serials = data["serials"]
    for serial, sensor in zip(serials, data["range_calibration"]["sensors"], strict=True):
        if queries.latest_calibration(db, demo_ws, serial) is None:
            cal = {k: v for k, v in sensor.items() if k != "index"}
            db.add(
                RangeCalibration(
                    workspace_id=demo_ws,
                    serial=serial,
                    method=data["range_calibration"].get("method", "ellipsoid"),
                    calibration=to_json(cal),
                )
            )
    db.commit()
    sensors = SensorMap(**dict(zip(SENSOR_POSITIONS, serials, strict=True)))
    recs = [_recording(db, blobs, demo_ws, folder, spec, sensors) for spec in data["recordings"]]
    document = SessionDocument.model_validate(data["document"])  # demo.json may be older
    document.takes = [
        Take(recording_id=rec.id, role=LEGACY_ROLES.get(spec["role"], spec["role"]))
        for spec, rec in zip(data["recordings"], recs, strict=True)
    ]
    document.active_take = document.take_with_role("motion")
    row, (_, edit_token), (_, view_token) = queries.new_session(
        db, workspace.id, document.model_dump(mode="json"), edit_label="demo"
    )
    db.commit()
    response.headers.update(SHARED_HEADERS)
    return DemoCreated(
        session_id=row.id,
        edit_token=edit_token,
        view_token=view_token,
        recording_ids=[r.id for r in recs],
    )
