"""Forget abandoned uploads: an unfinished tus upload nobody resumed for a week (and a failed
one after a day) gives its disk space back. Run now and then by every worker loop."""

from __future__ import annotations

import logging
from datetime import timedelta

from sqlalchemy import delete, or_, select
from sqlalchemy.orm import Session, sessionmaker

from accmocap.storage.blobs import LocalBlobStore, upload_key
from accmocap.storage.models import Upload, utcnow

log = logging.getLogger("accmocap.worker")


def expire_uploads(
    sessions: sessionmaker[Session], blobs: LocalBlobStore, unfinished_s: float, failed_s: float
) -> int:
    now = utcnow()
    stale = or_(
        (Upload.status == "uploading")
        & (Upload.created_at < now - timedelta(seconds=unfinished_s)),
        (Upload.status == "failed") & (Upload.created_at < now - timedelta(seconds=failed_s)),
    )
    with sessions() as db, db.begin():
        ids = list(db.scalars(select(Upload.id).where(stale)))
        if ids:
            db.execute(delete(Upload).where(Upload.id.in_(ids)))
    for upload_id in ids:
        blobs.delete(upload_key(upload_id))
    if ids:
        log.info("forgot %d abandoned upload(s)", len(ids))
    return len(ids)
