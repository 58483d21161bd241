"""The server decodes a recording with its board's stored profile (issue 9 item 3): a still
take on the mp3 card from a board whose reference sits at mid-supply (1.65 V) cannot tell its
start edge from the signal, so without the profile it is refused with the sentence that says
what to do; uploaded with a board that has the profile, the same file decodes, through the API
and the worker (in the app's process, and the `accmocap worker` command)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from accmocap.board_profile import boards_dir
from accmocap.decode.analysis import STILL_MESSAGE

WAV = {"Content-Type": "audio/wav"}


@pytest.fixture(scope="module")
def still_wav(tmp_path_factory):
    path = tmp_path_factory.mktemp("still") / "still.wav"
    cmd = [sys.executable, "-m", "accmocap.cli", "simulate", "--motion", "still"]
    cmd += ["--profile", "mp3", "--duration", "4", "--seed", "3"]
    cmd += ["--set", "reference_volts=1.65", "-o", str(path)]
    p = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return path


def _profile(reference_volts: float) -> dict:
    base = json.loads((boards_dir() / "accmocap-v1.json").read_text())
    base.pop("$schema", None)
    return base | {"name": "mid-supply reference", "reference_volts": reference_volts}


def test_a_still_take_is_refused_without_its_boards_profile_and_decodes_with_it(
    client, ws, worker, still_wav
):
    bare = ws.post("/boards", json={"name": "no profile yet"}).json()
    r = ws.post(
        "/recordings", params={"board": bare["id"]}, content=still_wav.read_bytes(), headers=WAV
    )
    assert r.status_code == 201, r.text
    refused = r.json()["id"]
    assert worker.run_once() is True
    rec = ws.get(f"/recordings/{refused}").json()
    assert rec["status"] == "failed"
    assert rec["error"] == STILL_MESSAGE

    board = ws.post("/boards", json={"name": "mine", "profile": _profile(1.65)}).json()
    r = ws.post(
        "/recordings", params={"board": board["id"]}, content=still_wav.read_bytes(), headers=WAV
    )
    decoded = r.json()["id"]
    # the command a deployment runs, on the same database and data folder
    s = client.app.state.settings
    env = {**os.environ, "ACCMOCAP_DATA_DIR": str(s.data_dir), "DATABASE_URL": s.database_url}
    p = subprocess.run(
        [sys.executable, "-m", "accmocap.cli", "worker", "--once", "--log-level", "warning"],
        env=env,
        check=False,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    rec = ws.get(f"/recordings/{decoded}").json()
    assert rec["status"] == "done", rec["error"]
    assert rec["frame_count"] > 100
    assert rec["report"]["board"] == "mid-supply reference"
    assert rec["report"]["start_edge"]["decided_by"] == "board profile"

    # the first board is given the profile: its take refused for want of one is decoded again
    r = ws.patch(f"/boards/{bare['id']}", json={"profile_id": board["profile_id"]})
    assert r.status_code == 200, r.text
    assert ws.get(f"/recordings/{refused}").json()["status"] == "queued"
    assert worker.run_once() is True
    rec = ws.get(f"/recordings/{refused}").json()
    assert rec["status"] == "done", rec["error"]
    assert rec["report"]["start_edge"]["decided_by"] == "board profile"


def test_a_refused_take_given_a_board_with_a_profile_is_decoded_again(
    client, ws, worker, still_wav
):
    rec_id = ws.post("/recordings", content=still_wav.read_bytes(), headers=WAV).json()["id"]
    assert worker.run_once() is True
    assert ws.get(f"/recordings/{rec_id}").json()["status"] == "failed"
    board = ws.post("/boards", json={"name": "mine", "profile": _profile(1.65)}).json()
    # a session with the board: the take added to it inherits the board and is decoded again
    doc = {"board": board["id"], "takes": [{"recording_id": rec_id}]}
    assert ws.post("/sessions", json={"document": doc}).status_code == 201
    assert ws.get(f"/recordings/{rec_id}").json()["status"] == "queued"
    assert worker.run_once() is True
    assert ws.get(f"/recordings/{rec_id}").json()["status"] == "done"


def test_a_boards_new_profile_or_none_decodes_its_takes_again_and_says_so(ws, worker, still_wav):
    """Turning a board's profile off, on again and changing it: the takes decoded with the old
    one are decoded again with the new one, their status saying why meanwhile; the same
    voltages stored again change nothing."""
    board = ws.post("/boards", json={"name": "mine", "profile": _profile(1.65)}).json()
    first_profile = board["profile_id"]
    r = ws.post(
        "/recordings", params={"board": board["id"]}, content=still_wav.read_bytes(), headers=WAV
    )
    rec_id = r.json()["id"]
    assert ws.get(f"/recordings/{rec_id}").json()["note"] is None  # a first decode
    assert worker.run_once() is True
    rec = ws.get(f"/recordings/{rec_id}").json()
    assert rec["status"] == "done" and rec["report"]["board_profile_id"] == first_profile

    def patched(body: dict) -> dict:
        r = ws.patch(f"/boards/{board['id']}", json=body)
        assert r.status_code == 200, r.text
        return ws.get(f"/recordings/{rec_id}").json()

    # off: decoded again without it, and this still take cannot be (the sentence says why)
    rec = patched({"profile_id": None})
    assert rec["status"] == "queued"
    assert rec["note"] == "decoding again with the board's new profile"
    listed = next(x for x in ws.get("/recordings").json()["items"] if x["id"] == rec_id)
    assert listed["note"] == rec["note"]
    # the progress stream's polls carry the note too, not only its first event
    polled = ws.http.app.state.events.read_job(rec_id)
    assert polled.status == "queued" and polled.note == rec["note"]
    assert worker.run_once() is True
    rec = ws.get(f"/recordings/{rec_id}").json()
    assert rec["status"] == "failed" and rec["error"] == STILL_MESSAGE and rec["note"] is None

    # on again: decodes with it
    rec = patched({"profile_id": first_profile})
    assert rec["status"] == "queued" and rec["note"]
    assert worker.run_once() is True
    rec = ws.get(f"/recordings/{rec_id}").json()
    assert rec["status"] == "done", rec["error"]
    assert rec["report"]["start_edge"]["decided_by"] == "board profile"

    # the same profile posted again (a new row, the same voltages): nothing to decode
    rec = patched({"profile": _profile(1.65)})
    assert rec["status"] == "done" and rec["note"] is None
    assert worker.run_once() is False

    # changed: decoded again, the report names the new profile
    rec = patched({"profile": _profile(1.65) | {"name": "mid-supply, renamed"}})
    assert rec["status"] == "queued" and rec["note"]
    assert worker.run_once() is True
    rec = ws.get(f"/recordings/{rec_id}").json()
    assert rec["status"] == "done" and rec["report"]["board"] == "mid-supply, renamed"
    assert (
        ws.get(f"/boards/{board['id']}").json()["profile_id"] == rec["report"]["board_profile_id"]
    )

    # a change while its decode is still queued makes no second job: it reads the profile then
    patched({"profile_id": None})
    rec = patched({"profile_id": first_profile})
    assert rec["status"] == "queued"
    assert worker.run_once() is True
    assert worker.run_once() is False
    assert ws.get(f"/recordings/{rec_id}").json()["report"]["board_profile_id"] == first_profile


def test_a_take_moved_to_a_board_with_another_profile_is_decoded_again(ws, worker, still_wav):
    with_profile = ws.post("/boards", json={"name": "mine", "profile": _profile(1.65)}).json()
    same = ws.post("/boards", json={"name": "twin", "profile_id": with_profile["profile_id"]})
    bare = ws.post("/boards", json={"name": "no profile"}).json()
    r = ws.post(
        "/recordings",
        params={"board": with_profile["id"]},
        content=still_wav.read_bytes(),
        headers=WAV,
    )
    rec_id = r.json()["id"]
    assert worker.run_once() is True
    # to a board with the same profile: nothing to do
    rec = ws.patch(f"/recordings/{rec_id}", json={"board_id": same.json()["id"]}).json()
    assert rec["status"] == "done" and rec["note"] is None
    # to a board without one: decoded again, and refused as a still take is without it
    rec = ws.patch(f"/recordings/{rec_id}", json={"board_id": bare["id"]}).json()
    assert (
        rec["status"] == "queued" and rec["note"] == "decoding again with the board's new profile"
    )
    assert worker.run_once() is True
    assert ws.get(f"/recordings/{rec_id}").json()["error"] == STILL_MESSAGE


def test_a_take_given_a_board_through_an_edit_link_is_decoded_again_with_its_profile(
    client, ws, worker, still_wav
):
    """The edit link's board choice decodes again as the workspace's PATCH does: a still take
    refused without a profile decodes once its board (with the profile) is set through a
    session's edit link by someone who holds nothing else."""
    session = ws.post("/sessions", json={"document": {"name": "shared"}}).json()
    rec_id = ws.post("/recordings", content=still_wav.read_bytes(), headers=WAV).json()["id"]
    assert worker.run_once() is True
    assert ws.get(f"/recordings/{rec_id}").json()["error"] == STILL_MESSAGE
    board = ws.post("/boards", json={"name": "mine", "profile": _profile(1.65)}).json()
    r = client.put(
        f"/api/s/{session['edit_token']}/workspace/recordings/{rec_id}/board",
        json={"board_id": board["id"]},
    )
    assert r.status_code == 200, r.text
    assert r.json()["status"] == "queued"
    assert worker.run_once() is True
    rec = ws.get(f"/recordings/{rec_id}").json()
    assert rec["status"] == "done", rec["error"]
    assert rec["report"]["start_edge"]["decided_by"] == "board profile"
