"""Give disk space back, run now and then by every worker loop:

- an unfinished tus upload nobody touched for ``upload_expire_s`` (counted from its last
  PATCH, so a long live capture is never cut) and a failed one after ``failed_upload_expire_s``;
- orphaned blobs: files no row names (a raw upload or a PATCH killed mid-body, a recording
  whose row was deleted), once they are older than ``orphan_blob_age_s`` (a blob being
  written right now is younger than that).
"""

from __future__ import annotations

import logging
import time
from datetime import timedelta

from sqlalchemy import delete, or_, select
from sqlalchemy.orm import Session, sessionmaker

from accmocap.storage.blobs import LocalBlobStore, upload_key
from accmocap.storage.models import Recording, Upload, looks_like_id, utcnow

log = logging.getLogger("accmocap.worker")


def expire_uploads(
    sessions: sessionmaker[Session], blobs: LocalBlobStore, unfinished_s: float, failed_s: float
) -> int:
    now = utcnow()
    stale = or_(
        (Upload.status == "uploading")
        & (Upload.updated_at < now - timedelta(seconds=unfinished_s)),
        (Upload.status == "failed") & (Upload.updated_at < now - timedelta(seconds=failed_s)),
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


def sweep_orphans(sessions: sessionmaker[Session], blobs: LocalBlobStore, min_age_s: float) -> int:
    """Delete blobs under uploads/, recordings/ and demo-incoming/ that no row names and that
    are older than ``min_age_s``; the number of files deleted."""
    cutoff = time.time() - min_age_s
    root = blobs.root
    candidates: list[tuple[str, str]] = []  # (kind, id or "") per old file
    paths = []
    for sub in ("uploads", "recordings", "demo-incoming"):
        base = root / sub
        if not base.is_dir():
            continue
        for path in base.rglob("*"):
            try:
                if not path.is_file() or path.stat().st_mtime > cutoff:
                    continue
            except FileNotFoundError:
                continue
            rel = path.relative_to(root).parts
            if sub == "uploads":
                candidates.append(("upload", rel[1] if len(rel) == 2 else ""))
            elif sub == "recordings":
                candidates.append(("recording", rel[1] if len(rel) >= 3 else ""))
            else:
                candidates.append(("incoming", ""))
            paths.append(path)
    if not paths:
        return 0
    uploads = {i for k, i in candidates if k == "upload" and looks_like_id(i)}
    recs = {i for k, i in candidates if k == "recording" and looks_like_id(i)}
    with sessions() as db:
        live_uploads = (
            set(db.scalars(select(Upload.id).where(Upload.id.in_(uploads)))) if uploads else set()
        )
        live_recs = (
            set(db.scalars(select(Recording.id).where(Recording.id.in_(recs)))) if recs else set()
        )
    removed = 0
    for (kind, ident), path in zip(candidates, paths, strict=True):
        named = (kind == "upload" and ident in live_uploads) or (
            kind == "recording" and ident in live_recs
        )
        if not named:
            path.unlink(missing_ok=True)
            removed += 1
    if removed:
        log.info("swept %d orphaned blob(s)", removed)
    return removed
