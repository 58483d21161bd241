"""Resumable uploads, tus 1.0.0: creation, HEAD, PATCH, 409 on a wrong offset, 412 on a wrong
version, deferred length (live capture), termination, and a resume after a dropped
connection against a real server."""

from __future__ import annotations

import base64
import socket
import time
from urllib.parse import urlsplit

import httpx
import pytest
from tests.conftest import new_workspace

TUS = {"Tus-Resumable": "1.0.0"}
CHUNK = {**TUS, "Content-Type": "application/offset+octet-stream"}


def meta(**kv: str) -> str:
    return ",".join(f"{k} {base64.b64encode(v.encode()).decode()}" for k, v in kv.items())


def create(ws, length: int | None, **headers: str):
    h = {**TUS, **headers}
    if length is None:
        h["Upload-Defer-Length"] = "1"
    else:
        h["Upload-Length"] = str(length)
    r = ws.post("/uploads", headers=h)
    assert r.status_code == 201, r.text
    assert r.headers["Tus-Resumable"] == "1.0.0"
    return r.headers["Location"]


def test_options_advertises_the_protocol(client, ws):
    r = ws.options("/uploads")
    assert r.status_code == 204
    assert r.headers["Tus-Version"] == "1.0.0"
    assert set(r.headers["Tus-Extension"].split(",")) >= {"creation", "termination"}
    assert int(r.headers["Tus-Max-Size"]) == 2 * 1024**3


def test_upload_in_chunks_becomes_a_recording(client, ws, board_wav):
    body = board_wav.read_bytes()
    loc = create(
        ws,
        len(body),
        **{"Upload-Metadata": meta(filename="field.wav", sensors="S1,S2,S3,S4,S5")},
    )
    head = client.head(loc, headers=TUS)
    assert head.status_code == 200 and head.headers["Upload-Offset"] == "0"
    assert head.headers["Upload-Length"] == str(len(body))
    assert head.headers["Cache-Control"] == "no-store"
    offset = 0
    for size in (1000, 50_000, len(body)):
        piece = body[offset : offset + size]
        r = client.patch(loc, content=piece, headers={**CHUNK, "Upload-Offset": str(offset)})
        assert r.status_code == 204, r.text
        offset += len(piece)
        assert r.headers["Upload-Offset"] == str(offset)
    rec_id = r.headers["Accmocap-Recording-Id"]
    rec = ws.get(f"/recordings/{rec_id}").json()
    assert rec["name"] == "field.wav" and rec["sensors"]["s5"] == "S5"
    assert ws.get(f"/recordings/{rec_id}/audio").content == body
    assert client.get(loc).json()["recording_id"] == rec_id
    # a client that retries the last PATCH is told it is complete
    again = client.patch(loc, content=b"", headers={**CHUNK, "Upload-Offset": str(len(body))})
    assert again.status_code == 204 and again.headers["Accmocap-Recording-Id"] == rec_id


def test_wrong_offset_is_409_and_wrong_version_412(client, ws):
    loc = create(ws, 100)
    r = client.patch(loc, content=b"x" * 10, headers={**CHUNK, "Upload-Offset": "5"})
    assert r.status_code == 409 and r.headers["Upload-Offset"] == "0"
    assert "HEAD" in r.json()["detail"]
    for bad in ({"Tus-Resumable": "0.2.2"}, {}):
        r = client.patch(
            loc,
            content=b"x",
            headers={
                **bad,
                "Content-Type": "application/offset+octet-stream",
                "Upload-Offset": "0",
            },
        )
        assert r.status_code == 412 and r.headers["Tus-Version"] == "1.0.0"
    r = ws.post("/uploads", headers={"Tus-Resumable": "2.0", "Upload-Length": "1"})
    assert r.status_code == 412
    r = client.patch(
        loc, content=b"x", headers={**TUS, "Upload-Offset": "0", "Content-Type": "audio/wav"}
    )
    assert r.status_code == 415


@pytest.mark.parametrize(
    "headers, status",
    [
        ({}, 400),  # neither Upload-Length nor Upload-Defer-Length
        ({"Upload-Length": "-3"}, 400),
        ({"Upload-Length": "lots"}, 400),
        ({"Upload-Length": str(10**18)}, 413),  # absurd declared size
        ({"Upload-Length": "10", "Upload-Metadata": "filename %%%"}, 400),
        ({"Upload-Length": "10", "Upload-Metadata": meta(sensors="a,b,c,d,e,f")}, 422),
    ],
)
def test_creation_refusals(client, ws, headers, status):
    r = ws.post("/uploads", headers={**TUS, **headers})
    assert r.status_code == status and isinstance(r.json()["detail"], str)


def test_body_past_upload_length_is_413(client, ws):
    loc = create(ws, 10)
    r = client.patch(loc, content=b"x" * 11, headers={**CHUNK, "Upload-Offset": "0"})
    assert r.status_code == 413
    assert client.head(loc, headers=TUS).headers["Upload-Offset"] == "0"


def test_deferred_length_for_live_capture(client, ws, board_wav):
    body = board_wav.read_bytes()
    loc = create(ws, None)
    assert client.head(loc, headers=TUS).headers["Upload-Defer-Length"] == "1"
    half = len(body) // 2
    r = client.patch(loc, content=body[:half], headers={**CHUNK, "Upload-Offset": "0"})
    assert r.status_code == 204 and "Accmocap-Recording-Id" not in r.headers
    r = client.patch(
        loc,
        content=body[half:],
        headers={**CHUNK, "Upload-Offset": str(half), "Upload-Length": str(len(body))},
    )
    assert r.status_code == 204 and r.headers["Accmocap-Recording-Id"]


def test_creation_with_upload(client, ws, board_wav):
    body = board_wav.read_bytes()
    r = ws.post("/uploads", content=body, headers={**CHUNK, "Upload-Length": str(len(body))})
    assert r.status_code == 201 and r.headers["Upload-Offset"] == str(len(body))
    assert ws.get(f"/recordings/{r.headers['Accmocap-Recording-Id']}").status_code == 200


def test_a_finished_upload_that_is_not_audio_is_422_and_stays_failed(client, ws):
    loc = create(ws, 20)
    r = client.patch(loc, content=b"not a wav at all....", headers={**CHUNK, "Upload-Offset": "0"})
    assert r.status_code == 422 and "not a sound file" in r.json()["detail"]
    assert client.get(loc).json()["status"] == "failed"
    assert ws.get("/recordings").json()["count"] == 0


def test_termination(client, ws):
    loc = create(ws, 100)
    client.patch(loc, content=b"x" * 10, headers={**CHUNK, "Upload-Offset": "0"})
    assert client.delete(loc, headers=TUS).status_code == 204
    assert client.head(loc, headers=TUS).status_code == 404
    r = client.patch(loc, content=b"x", headers={**CHUNK, "Upload-Offset": "10"})
    assert r.status_code == 404 and "no upload" in r.json()["detail"]


def _send_partial_patch(url: str, path: str, offset: int, declared: int, data: bytes) -> None:
    """A PATCH whose connection drops after ``data`` (declared longer): hotel Wi-Fi."""
    host, port = urlsplit(url).hostname, urlsplit(url).port
    with socket.create_connection((host, port)) as s:
        head = (
            f"PATCH {path} HTTP/1.1\r\nHost: {host}:{port}\r\nTus-Resumable: 1.0.0\r\n"
            f"Content-Type: application/offset+octet-stream\r\nUpload-Offset: {offset}\r\n"
            f"Content-Length: {declared}\r\n\r\n"
        )
        s.sendall(head.encode() + data)
        time.sleep(0.5)


def test_resume_after_a_dropped_connection(start_server, tmp_path, board_wav):
    server = start_server(tmp_path / "data", worker=False)
    body = board_wav.read_bytes()
    with httpx.Client(base_url=server.url, timeout=10) as http:
        ws = new_workspace(http)
        loc = ws.post("/uploads", headers={**TUS, "Upload-Length": str(len(body))}).headers[
            "Location"
        ]
        cut = len(body) // 3
        _send_partial_patch(server.url, loc, 0, len(body), body[:cut])
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            offset = int(http.head(loc, headers=TUS).headers["Upload-Offset"])
            if offset == cut:
                break
            time.sleep(0.1)
        assert offset == cut  # every byte that arrived was kept
        r = http.patch(loc, content=body[offset:], headers={**CHUNK, "Upload-Offset": str(offset)})
        assert r.status_code == 204
        rec_id = r.headers["Accmocap-Recording-Id"]
        assert ws.get(f"/recordings/{rec_id}/audio").content == body


def test_bytes_lost_on_disk_are_asked_for_again(client, ws):
    loc = create(ws, 100)
    client.patch(loc, content=b"x" * 40, headers={**CHUNK, "Upload-Offset": "0"})
    upload_id = loc.rsplit("/", 1)[1]
    path = client.app.state.blobs.local_path(f"uploads/{upload_id}")
    with open(path, "r+b") as fh:  # a power cut took the last 15 acknowledged bytes
        fh.truncate(25)
    r = client.patch(loc, content=b"y" * 60, headers={**CHUNK, "Upload-Offset": "40"})
    assert r.status_code == 409 and r.headers["Upload-Offset"] == "25"
    assert client.head(loc, headers=TUS).headers["Upload-Offset"] == "25"
    r = client.patch(loc, content=b"z" * 75, headers={**CHUNK, "Upload-Offset": "25"})
    assert r.status_code == 422  # complete now; it is not audio, but every byte arrived
    assert client.get(loc).json()["offset"] == 100


def test_x_http_method_override(client, ws):
    loc = create(ws, 4)
    r = client.post(
        loc,
        content=b"abcd",
        headers={**CHUNK, "Upload-Offset": "0", "X-HTTP-Method-Override": "PATCH"},
    )
    assert r.status_code == 422  # it arrived (and is not a WAV): the POST was taken as PATCH
    assert client.get(loc).json()["offset"] == 4
