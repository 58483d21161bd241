"""The bad-input corpus: nothing a person can send gives a 500; each refusal is JSON with a
line that says what to do; what passes the header check but cannot be decoded ends `failed`
with the decoder's message."""

from __future__ import annotations

import io
import struct

import numpy as np
import pytest
import soundfile as sf

WAV = {"Content-Type": "audio/wav"}


def wav_bytes(data: np.ndarray, rate: int = 48000, subtype: str = "PCM_16") -> bytes:
    buf = io.BytesIO()
    sf.write(buf, data, rate, subtype=subtype, format="WAV")
    return buf.getvalue()


@pytest.fixture(scope="module")
def board_bytes(board_wav) -> bytes:
    return board_wav.read_bytes()


def refused(r, status: int, *words: str) -> str:
    assert r.status_code == status, r.text
    assert r.headers["content-type"] == "application/json"
    detail = r.json()["detail"]
    assert isinstance(detail, str) and "\n" not in detail
    for w in words:
        assert w in detail
    return detail


def test_empty_body(client, ws):
    refused(ws.post("/recordings", content=b"", headers=WAV), 422, "empty")


def test_text_body(client, ws):
    r = ws.post("/recordings", content=b"just some notes\n" * 50, headers=WAV)
    refused(r, 422, "not a sound file")


def test_truncated_header(client, ws, board_bytes):
    r = ws.post("/recordings", content=board_bytes[:30], headers=WAV)
    refused(r, 422, "header is damaged or cut short")


def test_header_without_data(client, ws, board_bytes):
    header_end = board_bytes.index(b"data") + 8
    r = ws.post("/recordings", content=board_bytes[:header_end], headers=WAV)
    refused(r, 422, "no audio samples")


def test_mono(client, ws):
    body = wav_bytes(np.zeros(48000, dtype=np.float32))
    refused(ws.post("/recordings", content=body, headers=WAV), 422, "stereo")


def test_too_low_sample_rate(client, ws):
    body = wav_bytes(np.zeros((4000, 2), dtype=np.float32), rate=4000)
    refused(ws.post("/recordings", content=body, headers=WAV), 422, "Hz")


@pytest.mark.parametrize("ctype", ["text/plain", "application/json", "multipart/form-data", ""])
def test_wrong_content_type(client, ws, board_bytes, ctype):
    headers = {"Content-Type": ctype} if ctype else {}
    r = ws.post("/recordings", content=board_bytes, headers=headers)
    refused(r, 415, "audio/wav")


def test_declared_length_over_the_limit_is_413_before_reading(client, ws):
    client.app.state.settings.max_upload_bytes = 1000
    r = ws.post("/recordings", content=b"\0" * 2000, headers=WAV)
    refused(r, 413, "limit")


def test_absurd_sizes_in_the_header_are_repaired(client, ws, worker, board_bytes):
    # a recorder that died (or a live capture) leaves 0 or 0xFFFFFFFF in the size fields
    for size in (0, 0xFFFFFFFF):
        body = bytearray(board_bytes)
        data_at = body.index(b"data")
        body[4:8] = struct.pack("<I", size)
        body[data_at + 4 : data_at + 8] = struct.pack("<I", size)
        r = ws.post("/recordings", content=bytes(body), headers=WAV)
        assert r.status_code == 201, r.text
        assert r.json()["audio_frames"] > 0
    while worker.run_once():
        pass
    statuses = {r["status"] for r in ws.get("/recordings").json()["items"]}
    assert statuses == {"done"}


def decoded(ws, worker, body: bytes) -> dict:
    r = ws.post("/recordings", content=body, headers=WAV)
    assert r.status_code == 201, r.text
    while worker.run_once():
        pass
    return ws.get(f"/recordings/{r.json()['id']}").json()


def test_truncated_data_decodes_what_is_there(client, ws, worker, board_bytes):
    rec = decoded(ws, worker, board_bytes[: len(board_bytes) // 2 + 1])
    assert rec["status"] == "done"
    assert rec["duration_s"] == pytest.approx(1.5, abs=0.05)


def test_silence_fails_with_a_message(client, ws, worker):
    rec = decoded(ws, worker, wav_bytes(np.zeros((48000 * 2, 2), dtype=np.float32)))
    assert rec["status"] == "failed"
    assert "silent" in rec["error"] and "\n" not in rec["error"]


def test_no_sync_fails_with_a_message(client, ws, worker, tmp_path, stereo_wav):
    rec = decoded(ws, worker, stereo_wav(tmp_path / "noise.wav", 2.0).read_bytes())
    assert rec["status"] == "failed" and "sync" in rec["error"]


@pytest.mark.parametrize("subtype", ["PCM_U8", "PCM_24", "PCM_32", "FLOAT", "DOUBLE"])
def test_other_sample_formats_decode(client, ws, worker, board_wav, subtype):
    data, rate = sf.read(str(board_wav), dtype="float64")
    rec = decoded(ws, worker, wav_bytes(data, rate, subtype))
    assert rec["audio_subtype"] == subtype
    assert rec["status"] == "done", rec["error"]
    assert rec["frame_count"] > 100


def test_unknown_routes_and_methods_are_json(client, ws):
    refused(client.get("/api/nowhere"), 404)
    refused(client.put("/api/health"), 405)
    refused(ws.get("/recordings", params={"limit": "many"}), 422, "limit")
