"""The queries routes share (the template's crud.py): capabilities, recordings and their jobs,
sessions and links, range calibrations, quotas. Routers import from here, never from each
other."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from accmocap.api.errors import ApiError
from accmocap.api.tokens import MAX_TOKEN_CHARS, hash_token, new_token
from accmocap.jobs.queue import DECODING, DONE, FAILED, QUEUED, enqueue_many
from accmocap.settings import Settings
from accmocap.storage.models import (
    Board,
    BoardProfileRow,
    Job,
    RangeCalibration,
    Recording,
    SessionLink,
    SessionRow,
    Upload,
    Workspace,
    looks_like_id,
)

DEMO_KIND = "demo"


# -- workspaces ----------------------------------------------------------------------------
def workspace_by_token(db: Session, token: str) -> Workspace | None:
    if not 0 < len(token) <= MAX_TOKEN_CHARS:
        return None
    return db.scalars(select(Workspace).where(Workspace.token_hash == hash_token(token))).first()


def new_workspace(db: Session, name: str = "", kind: str = "user") -> tuple[Workspace, str]:
    """A workspace and its token (shown once; only the hash is kept). Not committed."""
    token = new_token()
    ws = Workspace(name=name, kind=kind, token_hash=hash_token(token))
    db.add(ws)
    db.flush()
    return ws, token


def demo_workspace(db: Session) -> Workspace:
    """The server's own workspace for the demo recordings and calibrations: it has no token,
    so nobody can add to it or change it through the API."""
    ws = db.scalars(select(Workspace).where(Workspace.kind == DEMO_KIND).limit(1)).first()
    if ws is None:
        ws = Workspace(name="demo", kind=DEMO_KIND, token_hash=None)
        db.add(ws)
        db.flush()
    return ws


# -- sessions and links --------------------------------------------------------------------
def link_by_token(db: Session, token: str) -> tuple[SessionLink, SessionRow] | None:
    if not 0 < len(token) <= MAX_TOKEN_CHARS:
        return None
    link = db.scalars(
        select(SessionLink).where(
            SessionLink.token_hash == hash_token(token), SessionLink.revoked_at.is_(None)
        )
    ).first()
    session = db.get(SessionRow, link.session_id) if link else None
    if link is None or session is None:
        return None
    return link, session


def add_link(db: Session, session_id: str, access: str, label: str = "") -> tuple[SessionLink, str]:
    token = new_token()
    link = SessionLink(
        session_id=session_id, token_hash=hash_token(token), access=access, label=label
    )
    db.add(link)
    return link, token


def new_session(
    db: Session, workspace_id: str, document: dict[str, Any], edit_label: str = "owner"
) -> tuple[SessionRow, tuple[SessionLink, str], tuple[SessionLink, str]]:
    """A session with one edit and one view link; not committed."""
    row = SessionRow(workspace_id=workspace_id, document=document, version=1)
    db.add(row)
    db.flush()
    edit = add_link(db, row.id, "edit", edit_label)
    view = add_link(db, row.id, "view", "")
    return row, edit, view


def session_recording_ids(document: dict[str, Any] | None) -> set[str]:
    """The recordings a session uses: its ``recordings`` list, every ``*_recording_id`` at the
    top, and the ``recording_id`` of each take."""
    doc = document or {}
    ids: set[str] = set()
    listed = doc.get("recordings")
    if isinstance(listed, list):
        ids.update(r for r in listed if isinstance(r, str))
    for key, value in doc.items():
        if key.endswith("recording_id") and isinstance(value, str):
            ids.add(value)
    takes = doc.get("takes")
    if isinstance(takes, list):
        for take in takes:
            if isinstance(take, dict) and isinstance(take.get("recording_id"), str):
                ids.add(take["recording_id"])
    return {i for i in ids if looks_like_id(i)}


def session_workspaces(db: Session, session: SessionRow) -> list[str]:
    """Workspaces whose recordings a session's links may reach: its own and the demo's."""
    demo = db.scalar(select(Workspace.id).where(Workspace.kind == DEMO_KIND).limit(1))
    return [session.workspace_id, *([demo] if demo else [])]


# -- recordings ----------------------------------------------------------------------------
def no_recording(recording_id: str) -> ApiError:
    return ApiError(404, f"no recording {recording_id[:64]!r} here: it may have been deleted")


def recording_in(db: Session, workspace_ids: Iterable[str], recording_id: str) -> Recording:
    rec = db.get(Recording, recording_id) if looks_like_id(recording_id) else None
    if rec is None or rec.workspace_id not in set(workspace_ids):
        raise no_recording(recording_id)
    return rec


def session_recording(db: Session, session: SessionRow, recording_id: str) -> Recording:
    """A recording the session uses (404 for any other, in any workspace)."""
    if recording_id not in session_recording_ids(session.document):
        raise no_recording(recording_id)
    return recording_in(db, session_workspaces(db, session), recording_id)


def latest_job(db: Session, recording_id: str) -> Job | None:
    return db.scalars(
        select(Job).where(Job.recording_id == recording_id).order_by(Job.id.desc()).limit(1)
    ).first()


def latest_jobs(db: Session, recording_ids: Iterable[str]) -> dict[str, Job]:
    """Each recording's latest job (as ``latest_job``), for many recordings in one query."""
    ids = list(set(recording_ids))
    if not ids:
        return {}
    newest = select(func.max(Job.id)).where(Job.recording_id.in_(ids)).group_by(Job.recording_id)
    return {job.recording_id: job for job in db.scalars(select(Job).where(Job.id.in_(newest)))}


def require_done(db: Session, rec: Recording, events_url: str) -> None:
    job = latest_job(db, rec.id)
    if job is None or job.status == FAILED:
        why = job.error if job else "it has no decode job"
        raise ApiError(409, f"the recording could not be decoded: {why}")
    if job.status != DONE:
        raise ApiError(
            409,
            f"the recording is still {job.status} ({job.progress:.0%}): "
            f"follow {events_url} and try again when it is done",
        )


# -- boards ------------------------------------------------------------------------------
SENSOR_POSITIONS = ("s1", "s2", "s3", "s4", "s5")


def board_in(db: Session, workspace_id: str, board_id: str) -> Board:
    """A board of the workspace, or 404 saying what to do."""
    board = db.get(Board, board_id) if looks_like_id(board_id) else None
    if board is None or board.workspace_id != workspace_id:
        raise ApiError(
            404,
            f"no board {board_id[:64]!r} in this workspace: it may have been deleted; "
            "choose another board or make a new one",
        )
    return board


def merged_sensors(own: dict[str, Any] | None, board: Board | None) -> dict[str, str | None]:
    """The serial at each position: the recording's own where it names one, else its board's."""
    mine, theirs = own or {}, (board.sensors if board is not None else None) or {}
    return {p: mine.get(p) or theirs.get(p) or None for p in SENSOR_POSITIONS}


def recording_sensors(db: Session, rec: Recording) -> dict[str, str | None]:
    board = db.get(Board, rec.board_id) if rec.board_id else None
    return merged_sensors(rec.sensors, board)


def give_board(db: Session, workspace_id: str, board_id: str | None, rec_ids: set[str]) -> int:
    """Recordings of the workspace that have no board get this one (a session's takes inherit
    the session's board), and are decoded again if their frames did not come from its
    profile; a board id that is not the workspace's changes nothing. Not committed; the number
    of recordings changed."""
    if not board_id or not rec_ids:
        return 0
    board = db.get(Board, board_id) if looks_like_id(board_id) else None
    if board is None or board.workspace_id != workspace_id:
        return 0
    recs = db.scalars(
        select(Recording).where(
            Recording.id.in_(rec_ids),
            Recording.workspace_id == workspace_id,
            Recording.board_id.is_(None),
        )
    ).all()
    for rec in recs:
        rec.board_id = board.id
    redecode_all_for_profile(db, recs, None, board.profile_id)
    return len(recs)


# a recording's second and later decode jobs are made only by redecode_for_profile
REDECODE_NOTE = "decoding again with the board's new profile"


def job_note(db: Session, job: Job | None, earlier_jobs: int | None = None) -> str | None:
    """What a person is told beside a queued or running job that decodes its recording again
    (``earlier_jobs``: the recording's jobs before this one, when the caller has counted)."""
    if job is None or job.status not in (QUEUED, DECODING):
        return None
    if earlier_jobs is None:
        earlier_jobs = db.scalar(
            select(func.count(Job.id)).where(Job.recording_id == job.recording_id, Job.id < job.id)
        )
    return REDECODE_NOTE if earlier_jobs else None


def decoded_profile_id(rec: Recording, profile_before: str | None) -> str | None:
    """The board profile a recording's frames were decoded with: the worker writes its id into
    the report; a report from before that names only the profile, taken to be the board's
    ``profile_before``."""
    report = rec.report or {}
    if "board_profile_id" in report:
        return report["board_profile_id"]
    return profile_before if report.get("board") else None


def _same_profile(
    db: Session, a: str | None, b: str | None, rows: dict[str, BoardProfileRow] | None = None
) -> bool:
    """Two profile rows with the same voltages decode alike (a PATCH of the same profile JSON
    stores a new row). ``rows``: the profile rows already read, by id."""
    if a == b:
        return True

    def row(pid: str | None) -> BoardProfileRow | None:
        if pid is None:
            return None
        return rows.get(pid) if rows is not None else db.get(BoardProfileRow, pid)

    row_a, row_b = row(a), row(b)
    return row_a is not None and row_b is not None and row_a.profile == row_b.profile


def redecode_for_profile(
    db: Session, rec: Recording, profile_before: str | None, profile_now: str | None
) -> bool:
    """The recording's board profile went from ``profile_before`` to ``profile_now`` (its
    board's profile changed, or it got another board): decode it again where its frames, or
    its refusal, came from another profile than the one it has now (issue 9 item 3: a still
    take refused without a profile decodes with one; frames decoded with a profile that is
    gone are decoded without it). A job still queued reads the profile when it starts. Not
    committed; True if a job was queued."""
    return redecode_all_for_profile(db, [rec], profile_before, profile_now) == 1


def redecode_all_for_profile(
    db: Session, recs: Iterable[Recording], profile_before: str | None, profile_now: str | None
) -> int:
    """``redecode_for_profile`` for many recordings (a board's) with a fixed number of
    queries: their latest jobs in one, the profiles they were decoded with in another; the
    number of jobs queued."""
    recs = list(recs)
    jobs = latest_jobs(db, (r.id for r in recs))
    wanted = {profile_before, profile_now} | {decoded_profile_id(r, profile_before) for r in recs}
    wanted.discard(None)
    rows = (
        {p.id: p for p in db.scalars(select(BoardProfileRow).where(BoardProfileRow.id.in_(wanted)))}
        if wanted
        else {}
    )
    stale_ids: list[str] = []
    for rec in recs:
        job = jobs.get(rec.id)
        if job is None or job.status == QUEUED:
            continue
        if job.status == DONE:
            decoded = decoded_profile_id(rec, profile_before)
            stale = not _same_profile(db, decoded, profile_now, rows)
        else:  # failed, or decoding right now with what was the profile when it started
            stale = not _same_profile(db, profile_before, profile_now, rows)
        if stale:
            stale_ids.append(rec.id)
    enqueue_many(db, stale_ids)
    return len(stale_ids)


# -- range calibrations -------------------------------------------------------------------
def latest_calibration(db: Session, workspace_id: str, serial: str) -> RangeCalibration | None:
    return db.scalars(
        select(RangeCalibration)
        .where(RangeCalibration.workspace_id == workspace_id, RangeCalibration.serial == serial)
        .order_by(RangeCalibration.created_at.desc(), RangeCalibration.id.desc())
        .limit(1)
    ).first()


def latest_calibrations(
    db: Session, workspace_id: str, serials: Iterable[str]
) -> dict[str, RangeCalibration]:
    """The newest range calibration of each serial that has one (latest_calibration's order:
    created_at, then id), in one query that reads only those rows, not each serial's history:
    the rows ranked per serial by a window function (SQLite 3.25+ and PostgreSQL)."""
    wanted = sorted(set(serials))
    if not wanted:
        return {}
    rank = (
        func.row_number()
        .over(
            partition_by=RangeCalibration.serial,
            order_by=(RangeCalibration.created_at.desc(), RangeCalibration.id.desc()),
        )
        .label("rank")
    )
    ranked = (
        select(RangeCalibration.id, rank)
        .where(RangeCalibration.workspace_id == workspace_id, RangeCalibration.serial.in_(wanted))
        .subquery()
    )
    rows = db.scalars(
        select(RangeCalibration)
        .join(ranked, RangeCalibration.id == ranked.c.id)
        .where(ranked.c.rank == 1)
    )
    return {row.serial: row for row in rows}


# -- quotas --------------------------------------------------------------------------------
def check_disk(settings: Settings) -> None:
    """Refuse new data when the data folder's disk is below its free-space watermark."""
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    free = shutil.disk_usage(settings.data_dir).free
    if free < settings.min_free_disk_bytes:
        raise ApiError(
            507,
            f"the server's disk has only {free // 2**20} MiB free: ask its operator to free "
            "space, then try again",
        )


def check_upload_quota(db: Session, settings: Settings, workspace_id: str, length: int) -> None:
    """Refuse an upload that would take the workspace past its recordings or bytes quota."""
    recordings, used = db.execute(
        select(func.count(Recording.id), func.coalesce(func.sum(Recording.size_bytes), 0)).where(
            Recording.workspace_id == workspace_id
        )
    ).one()
    open_uploads, pending = db.execute(
        select(func.count(Upload.id), func.coalesce(func.sum(Upload.offset), 0)).where(
            Upload.workspace_id == workspace_id, Upload.status == "uploading"
        )
    ).one()
    if recordings + open_uploads >= settings.workspace_max_recordings:
        raise ApiError(
            507,
            f"this workspace holds {recordings} recordings and {open_uploads} unfinished "
            f"uploads, its limit is {settings.workspace_max_recordings}: delete some first",
        )
    if open_uploads >= settings.workspace_max_open_uploads:
        raise ApiError(
            429,
            f"this workspace has {open_uploads} unfinished uploads: finish or cancel some first",
        )
    if int(used) + int(pending) + length > settings.workspace_max_bytes:
        raise ApiError(
            507,
            f"this workspace would hold more than {settings.workspace_max_bytes / 2**30:.1f} GiB "
            "of audio: delete recordings it no longer needs first",
        )


def check_session_quota(db: Session, settings: Settings, workspace_id: str) -> None:
    n = db.scalar(select(func.count(SessionRow.id)).where(SessionRow.workspace_id == workspace_id))
    if (n or 0) >= settings.workspace_max_sessions:
        raise ApiError(
            507,
            f"this workspace holds {n} sessions, its limit is {settings.workspace_max_sessions}",
        )


# -- the rows from before workspaces --------------------------------------------------------
LEGACY_LINK_FILE = "legacy-workspace-link.txt"


def claim_legacy_workspace(db: Session, settings: Settings) -> str | None:
    """Mint the token of the workspace the migration made for the rows from before
    workspaces, once, and write its link (``/w/<token>``) to a file only the server's user
    can read; the path of that file, or None when there is nothing to claim."""
    ws = db.scalars(
        select(Workspace).where(Workspace.kind == "legacy", Workspace.token_hash.is_(None))
    ).first()
    if ws is None:
        return None
    token = new_token()
    ws.token_hash = hash_token(token)
    path = settings.data_dir / LEGACY_LINK_FILE
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as fh:
        fh.write(
            "The recordings, calibrations and sessions made before workspaces are in this\n"
            "workspace. Open this link in the browser (after the server's address) and share it\n"
            f"with your team; then delete this file.\n\n/w/{token}\n"
        )
    db.commit()
    return str(path)
