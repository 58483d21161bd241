"""Give disk space back, run now and then by every worker loop:

- an unfinished tus upload nobody touched for ``upload_expire_s`` (counted from its last
  PATCH, so a long live capture is never cut) and a failed one after ``failed_upload_expire_s``;
- orphaned blobs: files no row names (a raw upload or a PATCH killed mid-body, a recording
  whose row was deleted), once they are older than ``orphan_blob_age_s`` (a blob being
  written right now is younger than that);
- partial files by the same rule: the hidden temporary names a writer killed mid-write leaves
  (the store's ``.KEY.XXXX.tmp``, the frames writer's ``.frames-XXXX/``), even beside a
  recording that lives on; never those in the folder of a recording whose decode job holds a
  live lease (a worker, maybe in another process, is writing them). The server also sweeps
  once when it starts (``sweep_on_start``), when a partial no live lease owns is stale
  whatever its age (the process that wrote it is gone), and logs how many files and how much
  space that gave back.
"""

from __future__ import annotations

import contextlib
import logging
import time
from dataclasses import dataclass
from datetime import timedelta
from pathlib import Path

from sqlalchemy import delete, or_, select
from sqlalchemy.orm import Session, sessionmaker

from accmocap.jobs.queue import DECODING
from accmocap.storage.blobs import LocalBlobStore, upload_key
from accmocap.storage.models import Job, Recording, Upload, looks_like_id, utcnow

log = logging.getLogger("accmocap.worker")
start_log = logging.getLogger("accmocap.api")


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


@dataclass(frozen=True)
class Swept:
    files: int
    bytes: int


def _partial(rel: tuple[str, ...]) -> bool:
    """A path only a writer at work uses: every hidden name under the store is one (the store's
    ``.KEY.XXXX.tmp`` until its atomic rename, the frames writer's ``.frames-XXXX/`` spools, a
    ``.part``); no row ever names one, and a killed writer (SIGKILL) leaves it behind, beside a
    recording that lives on (its next decode writes new ones)."""
    return any(part.startswith(".") for part in rel)


def sweep_blobs(
    sessions: sessionmaker[Session],
    blobs: LocalBlobStore,
    min_age_s: float,
    partial_min_age_s: float | None = None,
) -> Swept:
    """Delete what an interrupted write left, once older than ``min_age_s`` (a file being
    written right now is younger than that: the store's rule for a blob no row names):

    - partial files anywhere in the store (``_partial``), whoever's folder they are in, once
      older than ``partial_min_age_s`` (default ``min_age_s``; 0 at the server's start), but
      never under ``recordings/<id>/`` while a decode job of that recording holds a live lease
      (its worker, in this process or another, writes them now);
    - blobs under uploads/, recordings/ and demo-incoming/ that no row names (a raw upload
      killed mid-body, a recording whose row was deleted). A tus upload's file belongs to its
      upload row while that lives (``expire_uploads`` forgets it after ``upload_expire_s``).
    """
    now = time.time()
    cutoff = now - min_age_s
    partial_cutoff = now - (min_age_s if partial_min_age_s is None else partial_min_age_s)
    root = blobs.root
    candidates: list[tuple[str, str]] = []  # (kind, id or "") per old file
    paths: list[tuple[Path, int]] = []
    hidden_dirs: list[Path] = []
    for path in root.rglob("*"):
        rel = path.relative_to(root).parts
        try:
            if path.is_dir():
                if _partial(rel):
                    hidden_dirs.append(path)
                continue
            stat = path.stat()
        except FileNotFoundError:
            continue
        sub = rel[0]
        if _partial(rel):
            if stat.st_mtime > partial_cutoff:
                continue
            # a partial in a recording's folder is its decode's (the lease decides below)
            rec_id = rel[1] if sub == "recordings" and len(rel) >= 3 else ""
            candidates.append(("partial", rec_id))
        elif stat.st_mtime > cutoff:
            continue
        elif sub == "uploads":
            candidates.append(("upload", rel[1] if len(rel) == 2 else ""))
        elif sub == "recordings":
            candidates.append(("recording", rel[1] if len(rel) >= 3 else ""))
        elif sub == "demo-incoming":
            candidates.append(("incoming", ""))
        else:
            continue  # another kind of blob (an imported clip): its own rows decide
        paths.append((path, stat.st_size))
    if not paths:
        return Swept(0, 0)
    uploads = {i for k, i in candidates if k == "upload" and looks_like_id(i)}
    recs = {i for k, i in candidates if k == "recording" and looks_like_id(i)}
    leased = {i for k, i in candidates if k == "partial" and looks_like_id(i)}
    # asked after the walk: a worker takes its lease before it writes, so a partial seen above
    # whose writer is alive has its lease in the table by now
    with sessions() as db:
        live_leases = (
            set(
                db.scalars(
                    select(Job.recording_id).where(
                        Job.recording_id.in_(leased),
                        Job.status == DECODING,
                        Job.lease_expires_at > time.time(),
                    )
                )
            )
            if leased
            else set()
        )
        live_uploads = (
            set(db.scalars(select(Upload.id).where(Upload.id.in_(uploads)))) if uploads else set()
        )
        live_recs = (
            set(db.scalars(select(Recording.id).where(Recording.id.in_(recs)))) if recs else set()
        )
    removed = freed = 0
    for (kind, ident), (path, size) in zip(candidates, paths, strict=True):
        named = (
            (kind == "upload" and ident in live_uploads)
            or (kind == "recording" and ident in live_recs)
            or (kind == "partial" and ident in live_leases)
        )
        if not named:
            path.unlink(missing_ok=True)
            removed += 1
            freed += size
    for d in sorted(hidden_dirs, key=lambda p: len(p.parts), reverse=True):
        with contextlib.suppress(OSError):  # not empty: a writer at work (or a young file)
            d.rmdir()
    return Swept(removed, freed)


def sweep_orphans(sessions: sessionmaker[Session], blobs: LocalBlobStore, min_age_s: float) -> int:
    """``sweep_blobs`` as the worker loop runs it; the number of files deleted."""
    swept = sweep_blobs(sessions, blobs, min_age_s)
    if swept.files:
        log.info("swept %d orphaned blob(s)", swept.files)
    return swept.files


def sweep_on_start(
    sessions: sessionmaker[Session], blobs: LocalBlobStore, min_age_s: float
) -> Swept:
    """At the server's start: what a killed server (SIGKILL mid-upload, mid-decode) left, with
    one log line saying how many files and how much space. A partial file no live decode
    lease owns goes whatever its age: the process that was writing it is gone (a worker in
    another process holds its job's lease while it writes). Other blobs no row names keep the
    age rule; a tus upload's file is its row's and stays for the client to resume."""
    swept = sweep_blobs(sessions, blobs, min_age_s, partial_min_age_s=0.0)
    if swept.files:
        start_log.info(
            "removed %d file(s) left by interrupted uploads and writes (%s)",
            swept.files,
            _size(swept.bytes),
        )
    return swept


def _size(n: int) -> str:
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} bytes"
