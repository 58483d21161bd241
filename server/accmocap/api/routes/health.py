"""GET /api/health: the process answers and the database does."""

from __future__ import annotations

from fastapi import APIRouter
from sqlalchemy import func, select

from accmocap import __version__
from accmocap.api.deps import ReadDbDep
from accmocap.api.models import Health
from accmocap.storage.models import Job

router = APIRouter(tags=["health"])


@router.get("/health", response_model=Health)
def health(db: ReadDbDep) -> Health:
    queued = db.scalar(select(func.count()).select_from(Job).where(Job.status == "queued"))
    return Health(
        status="ok",
        version=__version__,
        database=db.get_bind().dialect.name,
        queued_jobs=queued or 0,
    )
