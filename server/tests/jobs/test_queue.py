"""The job queue on both backends: one claim per job however many workers race for it,
a lapsed lease lets another worker take the job, and a stale worker cannot touch it."""

from __future__ import annotations

import threading
import time

import pytest
from accmocap.jobs import queue
from accmocap.storage.db import make_engine, make_sessionmaker
from accmocap.storage.migrate import upgrade
from accmocap.storage.models import Job, Recording, Workspace


@pytest.fixture
def sessions(db_url):
    upgrade(db_url)
    engine = make_engine(db_url)
    yield make_sessionmaker(engine)
    engine.dispose()


def _recordings(sessions, n: int) -> list[str]:
    ids = []
    with sessions() as db:
        ws = Workspace(name="queue test")
        db.add(ws)
        db.flush()
        for i in range(n):
            rec = Recording(
                workspace_id=ws.id,
                name=f"r{i}",
                size_bytes=1,
                sample_rate_hz=48000,
                channels=2,
                audio_frames=1,
                audio_format="WAV",
                audio_subtype="PCM_16",
                duration_s=1.0,
            )
            db.add(rec)
            db.flush()
            queue.enqueue(db, rec.id)
            ids.append(rec.id)
        db.commit()
    return ids


def test_racing_workers_never_take_the_same_job(sessions):
    _recordings(sessions, 20)
    taken: list[int] = []
    lock = threading.Lock()

    def work(name: str) -> None:
        while True:
            claim = queue.claim(sessions, name, lease_s=60)
            if claim is None:
                return
            with lock:
                taken.append(claim.job_id)

    threads = [threading.Thread(target=work, args=(f"w{i}",)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(taken) == sorted(set(taken))
    assert len(taken) == 20


def test_lapsed_lease_is_taken_again_and_the_old_worker_is_locked_out(sessions):
    _recordings(sessions, 1)
    first = queue.claim(sessions, "crashed", lease_s=0.2)
    assert first is not None and first.attempts == 1
    assert queue.claim(sessions, "other", lease_s=60) is None  # the lease still runs
    time.sleep(0.3)
    second = queue.claim(sessions, "other", lease_s=60)
    assert second is not None and second.job_id == first.job_id and second.attempts == 2
    assert not queue.heartbeat(sessions, first, 60, 0.5)
    assert not queue.finish(sessions, first)
    assert queue.heartbeat(sessions, second, 60, 0.25)
    with sessions() as db:  # progress is readable from any other connection (any API process)
        assert db.get(Job, second.job_id).progress == 0.25
    assert queue.finish(sessions, second)
    with sessions() as db:
        job = db.get(Job, first.job_id)
        assert (job.status, job.progress, job.attempts) == ("done", 1.0, 2)


def test_failure_keeps_the_message_and_release_requeues(sessions):
    _recordings(sessions, 2)
    a = queue.claim(sessions, "w", 60)
    b = queue.claim(sessions, "w", 60)
    assert queue.finish(sessions, a, error="no sync signal on either channel")
    assert queue.release(sessions, b)
    again = queue.claim(sessions, "w2", 60)
    assert again.job_id == b.job_id and again.attempts == 1
    with sessions() as db:
        job = db.get(Job, a.job_id)
        assert job.status == "failed" and job.error == "no sync signal on either channel"


def test_a_job_that_keeps_killing_workers_fails_for_good(sessions):
    _recordings(sessions, 1)
    for _ in range(3):
        assert queue.claim(sessions, "w", lease_s=0.05, max_attempts=3) is not None
        time.sleep(0.1)
    assert queue.claim(sessions, "w", lease_s=0.05, max_attempts=3) is None
    assert queue.fail_exhausted(sessions, 3) == 1
    with sessions() as db:
        job = db.scalars(__import__("sqlalchemy").select(Job)).one()
        assert job.status == "failed" and "3 times" in job.error
