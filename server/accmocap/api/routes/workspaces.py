"""Workspaces: the capability every recording, upload, range calibration and session sits
behind. ``POST /api/workspaces`` makes one (the web app does on its first start and keeps the
token in the browser); ``GET /api/w/{workspace_token}`` tells what it holds. Whoever has the
token has the workspace: a team shares it as the link ``/w/<token>``.
"""

from __future__ import annotations

from datetime import datetime

from fastapi import APIRouter, Response
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import func, select

from accmocap.api import queries
from accmocap.api.deps import SHARED_HEADERS, DbDep, ReadDbDep, SettingsDep, Workspace
from accmocap.api.errors import ApiError
from accmocap.api.models import CleanStr, ErrorBody
from accmocap.api.openapi_links import WORKSPACE_LINKS
from accmocap.storage.models import Recording, SessionRow, Upload
from accmocap.storage.models import Workspace as WorkspaceRow

router = APIRouter(tags=["workspaces"])


class WorkspaceCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: CleanStr = Field(default="", max_length=255)


class WorkspaceCreated(BaseModel):
    id: str
    name: str
    token: str  # shown once; only its hash is kept. The link is /w/<token>


class WorkspaceUsage(BaseModel):
    recordings: int
    bytes: int  # bytes of audio
    sessions: int
    open_uploads: int


class WorkspaceQuotas(BaseModel):
    recordings: int
    bytes: int
    sessions: int
    open_uploads: int


class WorkspacePublic(BaseModel):
    id: str
    name: str
    created_at: datetime
    usage: WorkspaceUsage
    quotas: WorkspaceQuotas


@router.post(
    "/workspaces",
    status_code=201,
    response_model=WorkspaceCreated,
    responses={
        201: {"links": WORKSPACE_LINKS},
        507: {"model": ErrorBody, "description": "the server holds its most workspaces"},
    },
)
def create_workspace(
    body: WorkspaceCreate, settings: SettingsDep, db: DbDep, response: Response
) -> WorkspaceCreated:
    """A new, empty workspace; keep its token (the link ``/w/<token>`` shares it)."""
    count = db.scalar(select(func.count()).select_from(WorkspaceRow)) or 0
    if count >= settings.max_workspaces:
        raise ApiError(
            507,
            f"this server already holds {count} workspaces, its limit: ask its operator",
        )
    queries.check_disk(settings)
    ws, token = queries.new_workspace(db, body.name)
    db.commit()
    response.headers.update(SHARED_HEADERS)
    return WorkspaceCreated(id=ws.id, name=ws.name, token=token)


@router.get(
    "/w/{workspace_token}",
    response_model=WorkspacePublic,
    responses={404: {"model": ErrorBody, "description": "unknown workspace"}},
)
def read_workspace(
    workspace: Workspace, settings: SettingsDep, db: ReadDbDep, response: Response
) -> WorkspacePublic:
    """The workspace: its name and what it holds against its quotas."""
    row = db.get(WorkspaceRow, workspace.id)
    recordings, used = db.execute(
        select(func.count(Recording.id), func.coalesce(func.sum(Recording.size_bytes), 0)).where(
            Recording.workspace_id == workspace.id
        )
    ).one()
    sessions = db.scalar(
        select(func.count(SessionRow.id)).where(SessionRow.workspace_id == workspace.id)
    )
    uploads = db.scalar(
        select(func.count(Upload.id)).where(
            Upload.workspace_id == workspace.id, Upload.status == "uploading"
        )
    )
    response.headers.update(SHARED_HEADERS)
    return WorkspacePublic(
        id=workspace.id,
        name=workspace.name,
        created_at=row.created_at,
        usage=WorkspaceUsage(
            recordings=recordings,
            bytes=int(used),
            sessions=sessions or 0,
            open_uploads=uploads or 0,
        ),
        quotas=WorkspaceQuotas(
            recordings=settings.workspace_max_recordings,
            bytes=settings.workspace_max_bytes,
            sessions=settings.workspace_max_sessions,
            open_uploads=settings.workspace_max_open_uploads,
        ),
    )
