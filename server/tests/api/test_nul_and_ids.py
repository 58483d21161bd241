"""Characters a database cannot store (NUL) and ids that cannot exist: 4xx, never 500, on
both backends (PostgreSQL refuses NUL in text where SQLite would keep it)."""

from __future__ import annotations

import base64

import pytest

WAV = {"Content-Type": "audio/wav"}
TUS = {"Tus-Resumable": "1.0.0"}


@pytest.mark.parametrize(
    "method, path, kwargs",
    [
        ("get", "/recordings/a%00b", {}),
        ("get", "/recordings/a%00b/events", {}),
        ("get", "/sensors/a%00b/range-calibration", {}),
        ("get", "/sensors/a%00b/range-calibration/history", {}),
        ("head", "/uploads/a%00b", {"headers": TUS}),
        ("get", "/uploads/" + "f" * 32, {}),
        ("post", "/sensors/ok/range-calibration", {"json": {"recording_id": "a\x00"}}),
        ("post", "/sessions", {"json": {"document": {"name": "x\x00", "extra": "y\x00"}}}),
        (
            "post",
            "/uploads",
            {
                "headers": {
                    **TUS,
                    "Upload-Length": "10",
                    "Upload-Metadata": "filename " + base64.b64encode(b"a\x00").decode(),
                }
            },
        ),
    ],
)
def test_never_500(client, method, path, kwargs):
    r = getattr(client, method)(path, **kwargs)
    assert r.status_code < 500
    if method != "head" and r.status_code >= 400:
        assert isinstance(r.json()["detail"], str)


def test_nul_in_names_serials_and_labels_is_422(client, ws, board_wav):
    body = board_wav.read_bytes()
    for params in ({"name": "take\x00"}, {"sensors": "A\x00,B"}):
        r = ws.post("/recordings", content=body, headers=WAV, params=params)
        assert r.status_code == 422, params
    rec = ws.post("/recordings", content=body, headers=WAV).json()
    r = ws.patch(f"/recordings/{rec['id']}", json={"sensors": {"s1": "A\x00"}})
    assert r.status_code == 422
    s = ws.post("/sessions", json={}).json()
    r = client.post(f"/api/s/{s['edit_token']}/links", json={"label": "a\x00"})
    assert r.status_code == 422
    assert client.delete(f"/api/s/{s['edit_token']}/links/a%00").status_code == 404
