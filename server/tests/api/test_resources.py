"""Resources bounded by design: one poller per job whatever the number of its progress
streams, reads that never wait for SQLite's write lock, expiry from an upload's last PATCH,
orphaned blobs swept, and a tus offset that only counts bytes on disk."""

from __future__ import annotations

import asyncio
import os
import sqlite3
import time
from datetime import timedelta

import pytest
from accmocap.api.events import EventHub, stream_events
from accmocap.api.models import JobEvent
from accmocap.jobs.cleanup import expire_uploads, sweep_orphans
from accmocap.storage.models import Upload, utcnow

TUS = {"Tus-Resumable": "1.0.0"}
CHUNK = {**TUS, "Content-Type": "application/offset+octet-stream"}


def test_one_poll_per_job_however_many_streams_watch_it():
    reads: list[str] = []
    state = {"progress": 0.0}

    def read(recording_id: str) -> JobEvent:
        reads.append(recording_id)
        state["progress"] = min(1.0, state["progress"] + 0.1)
        status = "done" if state["progress"] >= 1.0 else "decoding"
        return JobEvent(status=status, progress=state["progress"], error=None)

    hub = EventHub(read, poll_s=0.01, max_streams=1000)
    first = JobEvent(status="decoding", progress=0.0, error=None)

    async def one() -> list[str]:
        return [e async for e in stream_events(hub, "r1", first, keepalive_s=5)]

    async def main() -> list[list[str]]:
        return await asyncio.gather(*(one() for _ in range(200)))

    streams = asyncio.run(main())
    assert all(s[-1].startswith("id:") and "event: done" in s[-1] for s in streams)
    assert len(reads) <= 12  # ten steps to done: one read per step, not 200 per step
    assert hub.streams == 0 and hub._watches == {}


def test_streams_past_the_cap_are_503_with_retry_after(client, ws, board_wav):
    rec = ws.post(
        "/recordings", content=board_wav.read_bytes(), headers={"Content-Type": "audio/wav"}
    )
    client.app.state.events.max_streams = 0
    r = ws.get(f"/recordings/{rec.json()['id']}/events")
    assert r.status_code == 503 and r.headers["Retry-After"] == "5"
    assert "progress streams" in r.json()["detail"]


@pytest.fixture(params=["sqlite"])
def db_url(request, tmp_path):
    return f"sqlite:///{tmp_path / 'test.sqlite3'}"


def test_reads_do_not_wait_for_the_write_lock(client, ws, settings):
    path = settings.sqlalchemy_url.removeprefix("sqlite:///")
    holder = sqlite3.connect(path, timeout=1, isolation_level=None)
    holder.execute("BEGIN IMMEDIATE")  # another writer holds the lock
    try:
        t0 = time.monotonic()
        assert client.get("/api/health").status_code == 200
        assert ws.get("/recordings").status_code == 200
        assert time.monotonic() - t0 < 2.0  # a write would have waited out its busy timeout
    finally:
        holder.execute("ROLLBACK")
        holder.close()


def test_expiry_counts_from_the_last_patch(client, ws, settings):
    loc = ws.post("/uploads", headers={**TUS, "Upload-Defer-Length": "1"}).headers["Location"]
    upload_id = loc.rsplit("/", 1)[1]
    state = client.app.state
    with state.sessions() as db:  # made eight days ago
        up = db.get(Upload, upload_id)
        up.created_at = up.updated_at = utcnow() - timedelta(days=8)
        db.commit()
    assert (
        client.patch(loc, content=b"x" * 10, headers={**CHUNK, "Upload-Offset": "0"}).status_code
        == 204
    )
    week = 7 * 24 * 3600.0
    assert expire_uploads(state.sessions, state.blobs, week, week) == 0  # active: kept
    with state.sessions() as db:
        up = db.get(Upload, upload_id)
        up.updated_at = utcnow() - timedelta(days=8)
        db.commit()
    assert expire_uploads(state.sessions, state.blobs, week, week) == 1
    assert state.blobs.size(f"uploads/{upload_id}") is None


def test_orphaned_blobs_are_swept_and_named_ones_kept(client, ws, board_wav):
    blobs = client.app.state.blobs
    rec = ws.post(
        "/recordings", content=board_wav.read_bytes(), headers={"Content-Type": "audio/wav"}
    )
    kept = blobs.local_path(f"recordings/{rec.json()['id']}/audio")
    loc = ws.post("/uploads", headers={**TUS, "Upload-Length": "10"}).headers["Location"]
    kept_upload = blobs.local_path(f"uploads/{loc.rsplit('/', 1)[1]}")
    orphans = [
        blobs.local_path("uploads/" + "a" * 32),  # a raw POST killed mid-body
        blobs.local_path("recordings/" + "b" * 32 + "/audio"),  # its row is gone
        blobs.local_path("demo-incoming/" + "c" * 32 + ".wav"),
    ]
    for p in orphans:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"x" * 1000)
    young = blobs.local_path("uploads/" + "d" * 32)
    young.write_bytes(b"still arriving")
    hour_ago = time.time() - 7200
    for p in (*orphans, kept, kept_upload):
        os.utime(p, (hour_ago, hour_ago))
    assert sweep_orphans(client.app.state.sessions, blobs, 3600) == 3
    assert not any(p.exists() for p in orphans)
    assert kept.exists() and kept_upload.exists() and young.exists()


def test_the_offset_moves_only_after_the_bytes_are_on_disk(client, ws, settings, monkeypatch):
    """A PATCH commits its offset every few MiB, each time after an fsync."""
    settings.upload_commit_bytes = 64 * 1024
    events: list[tuple[str, int]] = []
    from accmocap.api import body_stream
    from accmocap.api.routes import uploads

    real_fsync, real_commit, real_finish = os.fsync, uploads._commit_offset, uploads._finish

    def fsync(fd: int) -> None:
        events.append(("fsync", os.fstat(fd).st_size))
        real_fsync(fd)

    def commit(sessions, up_id, offset):
        events.append(("commit", offset))
        real_commit(sessions, up_id, offset)

    def finish(sessions, blobs, up_id, offset):
        events.append(("commit", offset))
        return real_finish(sessions, blobs, up_id, offset)

    monkeypatch.setattr(body_stream.os, "fsync", fsync)
    monkeypatch.setattr(uploads, "_commit_offset", commit)
    monkeypatch.setattr(uploads, "_finish", finish)
    loc = ws.post("/uploads", headers={**TUS, "Upload-Defer-Length": "1"}).headers["Location"]

    def body():
        for _ in range(8):
            yield b"y" * 65536

    r = client.patch(loc, content=body(), headers={**CHUNK, "Upload-Offset": "0"})
    assert r.status_code == 204 and r.headers["Upload-Offset"] == str(8 * 65536)
    commits = [(i, n) for i, (kind, n) in enumerate(events) if kind == "commit"]
    assert len(commits) >= 2 and commits[-1][1] == 8 * 65536  # on the way, and at the end
    for i, offset in commits:  # each commit follows an fsync of at least that many bytes
        assert events[i - 1][0] == "fsync" and events[i - 1][1] >= offset
