"""Recordings through the API with the real decoder: upload, decode, frames, audio, events."""

from __future__ import annotations

import json

import numpy as np
import pytest
from accmocap.api.frames_binary import decode_frames
from accmocap.decode import decode_file
from accmocap.decode.result import read_frames_csv

WAV = {"Content-Type": "audio/wav"}


def upload(ws, path, **params):
    r = ws.post("/recordings", content=path.read_bytes(), headers=WAV, params=params)
    assert r.status_code == 201, r.text
    return r.json()


def run_jobs(worker) -> None:
    while worker.run_once():
        pass


def test_upload_decode_and_read_back(client, ws, worker, board_wav, tmp_path):
    rec = upload(ws, board_wav, name="take 1", sensors="A1,B2,,D4,E5")
    assert rec["status"] == "queued" and rec["progress"] == 0.0
    assert rec["sample_rate_hz"] > 0 and rec["channels"] == 2
    assert rec["duration_s"] == pytest.approx(3.0, abs=0.01)
    assert rec["sensors"] == {"s1": "A1", "s2": "B2", "s3": None, "s4": "D4", "s5": "E5"}
    assert ws.get(f"/recordings/{rec['id']}").json()["name"] == "take 1"

    run_jobs(worker)
    done = ws.get(f"/recordings/{rec['id']}").json()
    assert done["status"] == "done" and done["progress"] == 1.0 and done["error"] is None
    assert done["report"]["sample_rate_hz"] == rec["sample_rate_hz"]
    assert done["frame_count"] > 100

    # frames.csv is byte for byte what the command line writes
    cli_csv = tmp_path / "cli.csv"
    decode_file(board_wav).to_csv(cli_csv)
    r = ws.get(f"/recordings/{rec['id']}/frames.csv")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    assert r.content == cli_csv.read_bytes()
    # a worker that died between `done` and writing frames.csv: the API makes the same file
    client.app.state.blobs.delete(f"recordings/{rec['id']}/frames.csv")
    again = ws.get(f"/recordings/{rec['id']}/frames.csv")
    assert again.content == cli_csv.read_bytes()

    # the binary form carries the same frames
    b = ws.get(f"/recordings/{rec['id']}/frames.bin")
    assert b.headers["content-type"] == "application/vnd.accmocap.frames"
    t_s, values, flags, calibrated = decode_frames(b.content)
    t_ref, v_ref, f_ref = read_frames_csv(cli_csv)
    assert not calibrated and values.shape == (done["frame_count"], 15)
    np.testing.assert_allclose(t_s, t_ref, atol=1e-6)
    np.testing.assert_allclose(values, v_ref, atol=2e-6)
    np.testing.assert_array_equal(flags, f_ref)
    n = done["frame_count"]
    assert int(b.headers["accmocap-frames-total"]) == n

    # a range of them (a page loads the first seconds first): the same numbers, and the
    # headers say how many there are in all and where the take ends
    part = ws.get(f"/recordings/{rec['id']}/frames.bin", params={"first": 100, "count": 50})
    assert part.status_code == 200
    t_p, v_p, f_p, _ = decode_frames(part.content)
    np.testing.assert_array_equal(t_p, t_s[100:150])
    np.testing.assert_array_equal(v_p, values[100:150])
    np.testing.assert_array_equal(f_p, flags[100:150])
    assert int(part.headers["accmocap-frames-total"]) == n
    assert int(part.headers["accmocap-frames-first"]) == 100
    assert float(part.headers["accmocap-frames-last-t"]) == t_s[-1]
    tail = ws.get(f"/recordings/{rec['id']}/frames.bin", params={"first": n - 5, "count": 99})
    assert decode_frames(tail.content)[0].shape == (5,)
    beyond = ws.get(f"/recordings/{rec['id']}/frames.bin", params={"first": n + 10})
    assert beyond.status_code == 200 and decode_frames(beyond.content)[0].shape == (0,)
    assert ws.get(f"/recordings/{rec['id']}/frames.bin", params={"first": -1}).status_code == 422


def test_list_is_newest_first_and_patch_sets_the_sensor_map(client, ws, board_wav):
    ids = [upload(ws, board_wav, name=f"take {i}")["id"] for i in range(3)]
    listed = ws.get("/recordings").json()
    assert [r["id"] for r in listed["items"]] == ids[::-1] and listed["count"] == 3
    r = ws.patch(f"/recordings/{ids[0]}", json={"sensors": {"s1": "SN-7"}})
    assert r.status_code == 200 and r.json()["sensors"]["s1"] == "SN-7"
    bad = ws.patch(f"/recordings/{ids[0]}", json={"sensors": {"s9": "x"}})
    assert bad.status_code == 422 and isinstance(bad.json()["detail"], str)


def test_audio_answers_range_requests(client, ws, board_wav):
    rec = upload(ws, board_wav)
    full = ws.get(f"/recordings/{rec['id']}/audio")
    assert full.status_code == 200 and full.content == board_wav.read_bytes()
    assert full.headers["accept-ranges"] == "bytes"
    part = ws.get(f"/recordings/{rec['id']}/audio", headers={"Range": "bytes=100-199"})
    assert part.status_code == 206
    assert part.content == board_wav.read_bytes()[100:200]
    assert part.headers["content-range"] == f"bytes 100-199/{board_wav.stat().st_size}"
    bad = ws.get(f"/recordings/{rec['id']}/audio", headers={"Range": "bytes=999999999-"})
    assert bad.status_code == 416
    head = ws.head(f"/recordings/{rec['id']}/audio")
    assert head.status_code == 200 and head.content == b""
    assert int(head.headers["content-length"]) == board_wav.stat().st_size


def test_frames_before_decoding_is_409_with_a_reason(client, ws, board_wav):
    rec = upload(ws, board_wav)
    r = ws.get(f"/recordings/{rec['id']}/frames.csv")
    assert r.status_code == 409 and "still queued" in r.json()["detail"]


def test_events_stream_progress_until_done(client, ws, worker, board_wav):
    rec = upload(ws, board_wav)
    run_jobs(worker)
    with ws.stream("GET", f"/recordings/{rec['id']}/events") as r:
        assert r.headers["content-type"].startswith("text/event-stream")
        text = "".join(r.iter_text())
    events = [block for block in text.split("\n\n") if block.startswith("id:")]
    last = dict(line.split(": ", 1) for line in events[-1].splitlines())
    assert last["event"] == "done"
    assert json.loads(last["data"]) == {
        "status": "done",
        "progress": 1.0,
        "error": None,
        "note": None,
    }


def test_unknown_recording_is_a_json_404(client, ws):
    for path in ("", "/frames.csv", "/frames.bin", "/audio", "/events"):
        r = ws.get(f"/recordings/nope{path}")
        assert r.status_code == 404 and "no recording" in r.json()["detail"]


def test_delete_removes_the_recording(client, ws, board_wav):
    rec = upload(ws, board_wav)
    assert ws.delete(f"/recordings/{rec['id']}").status_code == 204
    assert ws.get(f"/recordings/{rec['id']}").status_code == 404
