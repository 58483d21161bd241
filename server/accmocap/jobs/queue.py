"""The job queue, in the database, so any worker can take a job and a crash loses none.

A claim hands a job to one worker with a lease (a random token and an expiry time). The
worker's heartbeats extend the lease and record progress; every write names the token, so a
worker whose lease ran out (and whose job another worker took) can no longer touch the job.

Claiming: PostgreSQL uses ``SELECT ... FOR UPDATE SKIP LOCKED`` (concurrent claimers skip each
other's rows); SQLite runs one ``UPDATE ... WHERE id = (SELECT ...)`` statement, atomic under
its single write lock.
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass

from sqlalchemy import Engine, insert, or_, select, text, update
from sqlalchemy.orm import Session, sessionmaker

from accmocap.storage.models import Job, utcnow

QUEUED, DECODING, DONE, FAILED = "queued", "decoding", "done", "failed"
STATUSES = (QUEUED, DECODING, DONE, FAILED)


@dataclass(frozen=True)
class Claim:
    job_id: int
    recording_id: str
    lease_token: str
    attempts: int


def enqueue(db: Session, recording_id: str) -> Job:
    """Add a decode job for a recording (the caller commits)."""
    job = Job(recording_id=recording_id, status=QUEUED, progress=0.0)
    db.add(job)
    return job


def enqueue_many(db: Session, recording_ids: list[str]) -> None:
    """A decode job for each recording, in one statement (the caller commits)."""
    if recording_ids:
        rows = [{"recording_id": r, "status": QUEUED, "progress": 0.0} for r in recording_ids]
        db.execute(insert(Job), rows)


def _claimable(now_s: float, max_attempts: int):
    return or_(
        Job.status == QUEUED,
        (Job.status == DECODING) & (Job.lease_expires_at < now_s) & (Job.attempts < max_attempts),
    )


def claim(
    sessions: sessionmaker[Session], worker_id: str, lease_s: float, max_attempts: int = 3
) -> Claim | None:
    """Take the oldest claimable job (queued, or decoding with a lapsed lease), or None."""
    token = secrets.token_hex(16)
    now_s = time.time()
    values = {
        "status": DECODING,
        "worker_id": worker_id,
        "lease_token": token,
        "lease_expires_at": now_s + lease_s,
        "attempts": Job.attempts + 1,
        "started_at": utcnow(),
        "progress": 0.0,
    }
    with sessions() as db, db.begin():
        engine: Engine = db.get_bind()
        if engine.dialect.name == "postgresql":
            job_id = db.scalars(
                select(Job.id)
                .where(_claimable(now_s, max_attempts))
                .order_by(Job.id)
                .limit(1)
                .with_for_update(skip_locked=True)
            ).first()
            if job_id is None:
                return None
            db.execute(update(Job).where(Job.id == job_id).values(**values))
        else:
            oldest = select(Job.id).where(_claimable(now_s, max_attempts)).order_by(Job.id).limit(1)
            result = db.execute(
                update(Job)
                .where(Job.id == oldest.scalar_subquery())
                .values(**values)
                .returning(Job.id)
            )
            job_id = result.scalar()
            if job_id is None:
                return None
        job = db.get(Job, job_id)
        return Claim(job.id, job.recording_id, token, job.attempts)


def heartbeat(
    sessions: sessionmaker[Session], claim: Claim, lease_s: float, progress: float | None
) -> bool:
    """Extend the lease (and record progress); False when the job is no longer ours."""
    values: dict = {"lease_expires_at": time.time() + lease_s}
    if progress is not None:
        values["progress"] = min(max(float(progress), 0.0), 1.0)
    with sessions() as db, db.begin():
        result = db.execute(
            update(Job)
            .where(Job.id == claim.job_id, Job.lease_token == claim.lease_token)
            .where(Job.status == DECODING)
            .values(**values)
        )
        return result.rowcount == 1


def finish(
    sessions: sessionmaker[Session],
    claim: Claim,
    *,
    error: str | None = None,
    on_done: Callable[[Session], None] | None = None,
) -> bool:
    """End a claimed job: done, or failed with ``error``. ``on_done(db)`` runs in the same
    transaction (it stores the results) and only while the job is still ours."""
    with sessions() as db, db.begin():
        job = db.scalars(
            select(Job)
            .where(Job.id == claim.job_id, Job.lease_token == claim.lease_token)
            .where(Job.status == DECODING)
            .with_for_update()
        ).first()
        if job is None:
            return False
        if error is None and on_done is not None:
            on_done(db)
        job.status = FAILED if error is not None else DONE
        job.error = error
        job.progress = job.progress if error is not None else 1.0
        job.finished_at = utcnow()
        job.lease_token = None
        job.lease_expires_at = None
        return True


def release(sessions: sessionmaker[Session], claim: Claim) -> bool:
    """Give a claimed job back to the queue (a worker shutting down mid-job)."""
    with sessions() as db, db.begin():
        result = db.execute(
            update(Job)
            .where(Job.id == claim.job_id, Job.lease_token == claim.lease_token)
            .where(Job.status == DECODING)
            .values(
                status=QUEUED,
                progress=0.0,
                attempts=Job.attempts - 1,
                worker_id=None,
                lease_token=None,
                lease_expires_at=None,
            )
        )
        return result.rowcount == 1


def fail_exhausted(sessions: sessionmaker[Session], max_attempts: int) -> int:
    """Fail jobs whose lease lapsed ``max_attempts`` times (a recording that kills workers)."""
    now_s = time.time()
    with sessions() as db, db.begin():
        result = db.execute(
            update(Job)
            .where(Job.status == DECODING, Job.lease_expires_at < now_s)
            .where(Job.attempts >= max_attempts)
            .values(
                status=FAILED,
                error=(
                    f"decoding stopped {max_attempts} times without finishing: the file may be"
                    " too large for the worker's memory; try splitting the recording"
                ),
                finished_at=utcnow(),
                lease_token=None,
                lease_expires_at=None,
            )
        )
        return result.rowcount


def ping(engine: Engine) -> None:
    with engine.connect() as conn:
        conn.execute(text("SELECT 1"))
