"""The decode worker with the real decoder: results stored, progress recorded while it runs,
a shutdown gives the job back, and a worker that lost its lease drops its result."""

from __future__ import annotations

import time

from accmocap.jobs import queue
from accmocap.storage.blobs import frames_csv_key, frames_npz_key
from accmocap.storage.models import Job, Recording

WAV = {"Content-Type": "audio/wav"}


def _upload(ws, path) -> str:
    r = ws.post("/recordings", content=path.read_bytes(), headers=WAV)
    assert r.status_code == 201
    return r.json()["id"]


def _job(client, rec_id) -> Job:
    with client.app.state.sessions() as db:
        return db.query(Job).filter(Job.recording_id == rec_id).one()


def test_a_job_stores_frames_report_and_progress(client, ws, worker, board_wav):
    rec_id = _upload(ws, board_wav)
    assert worker.run_once() is True
    assert worker.run_once() is False  # nothing left
    job = _job(client, rec_id)
    assert (job.status, job.progress, job.attempts, job.error) == ("done", 1.0, 1, None)
    assert job.lease_token is None and job.finished_at is not None
    blobs = client.app.state.blobs
    assert blobs.size(frames_csv_key(rec_id)) > 0 and blobs.size(frames_npz_key(rec_id)) > 0
    with client.app.state.sessions() as db:
        rec = db.get(Recording, rec_id)
        assert rec.frame_count > 100 and rec.report["frames"] == rec.frame_count


def test_shutting_down_gives_the_job_back(client, ws, worker, board_wav):
    rec_id = _upload(ws, board_wav)
    claim = queue.claim(worker.sessions, "w", 60)
    worker.stop_event.set()  # the decoder's first progress callback sees it
    worker.process(claim)
    job = _job(client, rec_id)
    assert (job.status, job.attempts, job.lease_token) == ("queued", 0, None)


def test_a_worker_that_lost_its_lease_drops_its_result(client, ws, worker, board_wav):
    rec_id = _upload(ws, board_wav)
    stale = queue.claim(worker.sessions, "slow", lease_s=0.05)
    time.sleep(0.1)
    fresh = queue.claim(worker.sessions, "other", lease_s=60)
    assert fresh.job_id == stale.job_id
    worker.process(stale)  # decodes, then finds the job is no longer its own
    job = _job(client, rec_id)
    assert (job.status, job.worker_id, job.lease_token) == ("decoding", "other", fresh.lease_token)


def test_abandoned_uploads_are_forgotten(client, ws, worker):
    tus = {"Tus-Resumable": "1.0.0"}
    loc = ws.post("/uploads", headers={**tus, "Upload-Length": "100"}).headers["Location"]
    client.patch(
        loc,
        content=b"x" * 10,
        headers={**tus, "Upload-Offset": "0", "Content-Type": "application/offset+octet-stream"},
    )
    worker.settings.upload_expire_s = 3600
    worker.run_once()
    assert client.head(loc, headers=tus).status_code == 200  # an hour is not abandoned
    worker.settings.upload_expire_s = 0
    worker._next_cleanup = 0.0
    worker.run_once()
    assert client.head(loc, headers=tus).status_code == 404
    upload_id = loc.rsplit("/", 1)[1]
    assert client.app.state.blobs.size(f"uploads/{upload_id}") is None
