"""A server killed mid-write (SIGKILL) leaves partial files: a raw upload cut mid-body, a
decode's temporary frames beside the recording it was decoding. The next start removes the
partial files no live writer owns, whatever their age (a decode's are owned while its job's
lease is live: a worker in another process writes them), and the blobs no row names by the
store's age rule (not a live tus upload's file), and says in one log line how many and how
much space."""

from __future__ import annotations

import logging
import os
import time

from sqlalchemy import update
from tests.conftest import WorkspaceClient, new_workspace

TUS = {"Tus-Resumable": "1.0.0"}
CHUNK = {**TUS, "Content-Type": "application/offset+octet-stream"}
WAV = {"Content-Type": "audio/wav"}


def test_a_start_removes_only_the_partial_files_no_live_writer_owns(settings, board_wav, caplog):
    from accmocap.api.app import create_app
    from accmocap.jobs.cleanup import sweep_blobs
    from accmocap.storage.models import Job
    from fastapi.testclient import TestClient

    with TestClient(create_app(settings)) as c:
        ws = new_workspace(c)
        rec = ws.post("/recordings", content=board_wav.read_bytes(), headers=WAV).json()["id"]
        live = ws.post("/recordings", content=board_wav.read_bytes(), headers=WAV).json()["id"]
        loc = ws.post("/uploads", headers={**TUS, "Upload-Length": "100"}).headers["Location"]
        r = ws.patch(loc, content=b"x" * 40, headers={**CHUNK, "Upload-Offset": "0"})
        assert r.status_code == 204
        sessions, blobs = c.app.state.sessions, c.app.state.blobs
        with sessions() as db, db.begin():  # rec: the killed server's decode, its lease lapsed;
            # live: a decode another worker process is running now (its lease renewed)
            for rec_id, lease in ((rec, time.time() - 5), (live, time.time() + 60)):
                n = db.execute(
                    update(Job)
                    .where(Job.recording_id == rec_id)
                    .values(status="decoding", lease_expires_at=lease, lease_token="t" * 32)
                ).rowcount
                assert n == 1
    up = loc.rsplit("/", 1)[1]
    root = settings.blob_dir
    stale = {  # what the kill left: no writer owns any of it now
        f"recordings/{rec}/.frames.npz.k3j2x9.tmp": 5000,  # a decode killed before its rename
        f"recordings/{rec}/.frames-a1b2c3/values.f64": 7000,  # that decode's spools
        "uploads/" + "a" * 32: 3000,  # a raw POST killed mid-body: no row names it
        "clips/" + "b" * 32 + "/." + "c" * 32 + ".npz.q1w2e3.tmp": 1000,  # a clip half stored
    }
    just_killed = {  # written a moment before the kill: young, but its writer is gone
        f"recordings/{rec}/.frames.csv.m5n6b7.tmp": 2000,
        f"recordings/{rec}/.frames-d4e5f6/t.f64": 1000,
    }
    young = {  # being written right now (another worker's decode, a body still arriving)
        f"recordings/{live}/.frames.csv.z8y7x6.tmp": 2000,
        "uploads/" + "d" * 32: 2000,
    }
    live_old = f"recordings/{live}/.frames-g7h8i9/values.f64"  # that decode's, an hour in
    old = {**stale, live_old: 4000}
    for key, size in {**old, **just_killed, **young}.items():
        path = root / key
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"\0" * size)
    owned = [root / f"uploads/{up}", root / f"recordings/{rec}/audio"]  # rows name them
    two_hours_ago = time.time() - 7200
    for path in [*(root / k for k in old), *owned]:
        os.utime(path, (two_hours_ago, two_hours_ago))

    with (
        caplog.at_level(logging.INFO, logger="accmocap.api"),
        TestClient(create_app(settings)) as c,
    ):
        # the live upload resumes where it was; the recording's audio plays
        assert c.head(loc, headers=TUS).headers["Upload-Offset"] == "40"
        assert WorkspaceClient(c, ws.token).get(f"/recordings/{rec}/audio").status_code == 200
    assert [k for k in {**stale, **just_killed} if (root / k).exists()] == []
    assert not (root / f"recordings/{rec}/.frames-a1b2c3").exists()  # their folders too
    assert not (root / f"recordings/{rec}/.frames-d4e5f6").exists()
    assert [k for k in [*young, live_old] if not (root / k).exists()] == []
    assert all(p.exists() for p in owned)
    said = [r.getMessage() for r in caplog.records if "interrupted" in r.getMessage()]
    assert said == ["removed 6 file(s) left by interrupted uploads and writes (18.6 KiB)"]
    # the worker's hourly clean-up leaves the live decode's files too, however old
    assert sweep_blobs(sessions, blobs, 3600.0).files == 0
    assert (root / live_old).exists()

    # nothing more to remove: the next start says nothing
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="accmocap.api"), TestClient(create_app(settings)):
        pass
    assert not [r for r in caplog.records if "interrupted" in r.getMessage()]
