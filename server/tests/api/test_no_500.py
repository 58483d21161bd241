"""Every malformed input of issue 11 answers 4xx with a sentence, never 500; bodies are
refused at their limit before they are parsed; a header's absurd sample rate is refused."""

from __future__ import annotations

import base64
import json
import struct

import pytest
from accmocap.api.app import create_app
from fastapi.testclient import TestClient

TUS = {"Tus-Resumable": "1.0.0"}
CHUNK = {**TUS, "Content-Type": "application/offset+octet-stream"}


def sentence(r, status: int) -> str:
    assert r.status_code == status, r.text
    detail = r.json()["detail"]
    assert isinstance(detail, str) and len(detail) > 15
    return detail


def _loc(ws, **headers):
    r = ws.post("/uploads", headers={**TUS, "Upload-Length": "10", **headers})
    assert r.status_code == 201, r.text
    return r.headers["Location"]


@pytest.mark.parametrize("value", ["²", "١٢", "-1", "1e3", " 5", "9" * 20])
def test_tus_numbers_are_ascii_digits(client, ws, value):
    raw = value.encode("utf-8")  # as bytes: the server reads them as latin-1
    sentence(ws.post("/uploads", headers={**TUS, "Upload-Length": raw}), 400)
    loc = _loc(ws)
    sentence(client.patch(loc, content=b"x", headers={**CHUNK, "Upload-Offset": raw}), 400)


@pytest.mark.parametrize(
    "meta", ["filename ÿÿÿÿ", "filename !!!!", "filename YQ", "a b c", "filename " + "x" * 5000]
)
def test_tus_metadata_that_is_not_base64_is_400(ws, meta):
    raw = meta.encode("utf-8")
    headers = {**TUS, "Upload-Length": "10", "Upload-Metadata": raw}
    sentence(ws.post("/uploads", headers=headers), 400)


def test_web_paths_with_nul_or_too_long_are_404(client, tmp_path, settings):
    dist = tmp_path / "dist"
    dist.mkdir()
    (dist / "index.html").write_text("<!doctype html><title>accmocap</title>")
    settings.web_dist = dist
    for path in ("/index.html%00.js", "/" + "a" * 300, "/x/" + "b" * 250 + "/c"):
        sentence(client.get(path), 404)
    assert client.get("/s/some-link").status_code == 200  # client routes still get the app


def test_a_document_nested_too_deep_is_refused_at_input(client, ws):
    for depth in (65, 300, 5000):
        deep = "[" * depth + "]" * depth
        body = '{"document": {"name": "x", "extra": ' + deep + "}}"
        r = ws.post("/sessions", content=body, headers={"Content-Type": "application/json"})
        assert "nested" in sentence(r, 422)


def test_a_lone_surrogate_is_refused_and_never_breaks_a_view_link(client, ws):
    made = ws.post("/sessions", json={"document": {"name": "fine"}}).json()
    body = '{"document": {"name": "a\\ud800"}}'
    for r in (
        ws.post("/sessions", content=body, headers={"Content-Type": "application/json"}),
        client.put(
            f"/api/s/{made['edit_token']}",
            content=body,
            headers={"Content-Type": "application/json", "If-Match": '"1"'},
        ),
    ):
        assert "surrogate" in sentence(r, 422)
    view = client.get(f"/api/s/{made['view_token']}")
    assert view.status_code == 200 and view.json()["document"]["name"] == "fine"


def test_bodies_are_refused_at_their_limit_before_the_token_is_looked_up(client, settings):
    limit = settings.max_json_bytes
    big = b'{"document": {"name": "' + b"x" * (limit + 10) + b'"}}'
    r = client.put(f"/api/s/{'z' * 43}", content=big, headers={"Content-Type": "application/json"})
    assert "larger than" in sentence(r, 413)  # not the 404 of the unknown link: never parsed

    def chunks():  # no Content-Length: counted while it streams
        for _ in range(limit // 65536 + 2):
            yield b" " * 65536

    r = client.put(
        f"/api/s/{'z' * 43}", content=chunks(), headers={"Content-Type": "application/json"}
    )
    sentence(r, 413)


def _wav_header(rate: int, frames: int = 1000) -> bytes:
    data = b"\x00" * (frames * 4)
    fmt = struct.pack("<HHIIHH", 1, 2, rate, rate * 4, 4, 16)
    return (
        b"RIFF"
        + struct.pack("<I", 36 + len(data))
        + b"WAVEfmt "
        + struct.pack("<I", 16)
        + fmt
        + b"data"
        + struct.pack("<I", len(data))
        + data
    )


def test_a_20_mhz_header_is_refused_before_any_decode(ws):
    r = ws.post(
        "/recordings", content=_wav_header(20_000_000), headers={"Content-Type": "audio/wav"}
    )
    assert "384000 Hz" in sentence(r, 422)
    assert ws.get("/recordings").json()["count"] == 0  # no job was made
    ok = ws.post("/recordings", content=_wav_header(384_000), headers={"Content-Type": "audio/wav"})
    assert ok.status_code == 201


def test_demo_needs_a_json_request(ws):
    for kw in (
        {},
        {"data": {"a": "1"}},
        {"content": b"{}", "headers": {"Content-Type": "text/plain"}},
    ):
        r = ws.post("/demo", **kw)
        assert r.status_code in (415, 422), kw  # a cross-site form cannot make demo sessions
        assert isinstance(r.json()["detail"], str)


def test_tus_metadata_round_trips(client, ws):
    name = "take ünïcode.wav"
    meta = f"filename {base64.b64encode(name.encode()).decode()}"
    loc = _loc(ws, **{"Upload-Metadata": meta})
    head = client.head(loc, headers=TUS)
    assert head.headers["Upload-Metadata"] == meta
    assert json.loads(json.dumps(client.get(loc).json()))["offset"] == 0


def test_non_finite_float_samples_fail_with_a_clear_reason(client, ws, worker, tmp_path):
    import numpy as np
    import soundfile as sf

    for bad in (np.inf, np.nan):
        data = np.zeros((48000, 2), dtype=np.float32)
        data[30000, 0] = bad
        path = tmp_path / "bad.wav"
        sf.write(str(path), data, 48000, subtype="FLOAT")
        rec = ws.post(
            "/recordings", content=path.read_bytes(), headers={"Content-Type": "audio/wav"}
        )
        assert rec.status_code == 201
        while worker.run_once():
            pass
        got = ws.get(f"/recordings/{rec.json()['id']}").json()
        assert got["status"] == "failed"
        assert "NaN or infinite sample at 0.625 s" in got["error"]


def test_a_lost_header_is_a_400_not_a_500(settings):
    with TestClient(create_app(settings)) as c:
        r = c.get("/api/health", headers={"Host": ""})
        assert r.status_code == 421
