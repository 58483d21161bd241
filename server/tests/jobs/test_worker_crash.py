"""A decode worker killed mid-job: the job is taken again when its lease runs out and
completes; a restarted server still has everything."""

from __future__ import annotations

import signal
import time

import httpx
import pytest
from accmocap.decode import decode_file
from tests.conftest import WorkspaceClient, new_workspace

FAST_LEASE = {
    "ACCMOCAP_JOB_LEASE_S": "2",
    "ACCMOCAP_JOB_HEARTBEAT_S": "0.2",
    "ACCMOCAP_WORKER_POLL_S": "0.1",
}


@pytest.fixture(scope="module")
def long_wav(tmp_path_factory, simulated_wav):
    # long enough that the decode takes a few seconds: there is a "mid-job" to kill it in
    path = tmp_path_factory.mktemp("long") / "long.wav"
    return simulated_wav(path, motion="static", profile="ideal", duration_s=90.0, seed=5)


def wait_for(ws, rec_id, predicate, timeout_s=90.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        rec = ws.get(f"/recordings/{rec_id}").json()
        if predicate(rec):
            return rec
        time.sleep(0.02)
    raise AssertionError(f"timed out; last state {rec}")


def test_killed_worker_job_completes_after_restart(
    db_url, tmp_path, long_wav, start_server, start_worker
):
    data = tmp_path / "data"
    server = start_server(data, db_url, worker=False, env=FAST_LEASE)
    with httpx.Client(base_url=server.url, timeout=30) as http:
        ws = new_workspace(http)
        # the kill must land mid-decode (claimed, nothing stored yet): the decode takes about
        # a second, and on a loaded machine this loop may see the job only once it is done, or
        # the kill may come after the worker finished. Then that try shows nothing about a
        # crash, and it is tried again with a new recording: what the state says after the
        # kill decides, not a guess of how long the decode takes.
        for _ in range(5):
            with open(long_wav, "rb") as fh:
                r = ws.post("/recordings", content=fh, headers={"Content-Type": "audio/wav"})
            assert r.status_code == 201, r.text
            rec_id = r.json()["id"]
            first = start_worker(data, db_url, env=FAST_LEASE)
            rec = wait_for(ws, rec_id, lambda r: r["status"] != "queued")
            first.proc.send_signal(signal.SIGKILL)
            first.proc.wait(10)
            if ws.get(f"/recordings/{rec_id}").json()["status"] == "decoding":
                break
        else:
            pytest.fail("the first worker finished each of 5 decodes before it was killed")
        assert rec["status"] == "decoding" and rec["attempts"] == 1

        start_worker(data, db_url, env=FAST_LEASE)
        # the lease (2 s) runs out, the new worker takes the job and decodes it; on a loaded
        # machine that can take long: waited for, not assumed
        done = wait_for(ws, rec_id, lambda r: r["status"] in ("done", "failed"), timeout_s=300.0)
        assert done["status"] == "done", done["error"]
        assert done["attempts"] == 2 and done["progress"] == 1.0

        cli_csv = tmp_path / "cli.csv"
        decode_file(long_wav).to_csv(cli_csv)
        assert ws.get(f"/recordings/{rec_id}/frames.csv").content == cli_csv.read_bytes()

    # a restart of the API loses nothing
    server.stop()
    again = start_server(data, db_url, worker=False, env=FAST_LEASE)
    with httpx.Client(base_url=again.url, timeout=30) as http:
        ws = WorkspaceClient(http, ws.token)
        rec = ws.get(f"/recordings/{rec_id}").json()
        assert rec["status"] == "done" and rec["frame_count"] == done["frame_count"]
