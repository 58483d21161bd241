"""Every route behind a capability: a workspace reaches its own recordings, uploads, range
calibrations and sessions and nothing else; a session's links reach exactly the recordings
that session uses, read only; there is no global list. Tokens are stored hashed."""

from __future__ import annotations

import hashlib
import logging

import pytest
from accmocap.api.log_redact import redact
from accmocap.storage.models import Workspace
from sqlalchemy import select
from tests.conftest import new_workspace

WAV = {"Content-Type": "audio/wav"}
POSTED = {"offset_fs": [0.0, 0.0, 0.0], "matrix_g_per_fs": [[2, 0, 0], [0, 2, 0], [0, 0, 2]]}


@pytest.fixture
def two(client):
    return new_workspace(client, "studio A"), new_workspace(client, "studio B")


def _upload(ws, wav, name="take"):
    r = ws.post(f"/recordings?name={name}", content=wav.read_bytes(), headers=WAV)
    assert r.status_code == 201, r.text
    return r.json()["id"]


def test_no_route_lists_or_reaches_anything_without_a_capability(client, two, board_wav):
    a, _b = two
    rec = _upload(a, board_wav)
    for path in (
        "/api/recordings",
        f"/api/recordings/{rec}",
        f"/api/recordings/{rec}/audio",
        "/api/uploads",
        "/api/sensors",
        "/api/demo",
    ):
        r = client.get(path)
        assert r.status_code == 404, path
    unknown = client.get(f"/api/w/{'x' * 43}/recordings")
    assert unknown.status_code == 404
    assert "workspace link is unknown" in unknown.json()["detail"]


def test_a_workspace_reaches_only_its_own(client, two, board_wav):
    a, b = two
    rec = _upload(a, board_wav)
    assert [r["id"] for r in a.get("/recordings").json()["items"]] == [rec]
    assert b.get("/recordings").json() == {"items": [], "count": 0}
    for method, path, kw in (
        ("GET", f"/recordings/{rec}", {}),
        ("GET", f"/recordings/{rec}/audio", {}),
        ("GET", f"/recordings/{rec}/frames.csv", {}),
        ("GET", f"/recordings/{rec}/events", {}),
        ("PATCH", f"/recordings/{rec}", {"json": {"name": "renamed by B"}}),
        ("DELETE", f"/recordings/{rec}", {}),
    ):
        assert b.request(method, path, **kw).status_code == 404, (method, path)
    assert a.get(f"/recordings/{rec}").json()["name"] == "take"  # untouched
    # a recording of another workspace cannot be the sweep of a calibration either
    r = b.post("/sensors/S1/range-calibration", json={"recording_id": rec, "position": "s1"})
    assert r.status_code == 404


def test_range_calibrations_are_names_within_a_workspace(two):
    a, b = two
    assert a.post("/sensors/A17/range-calibration", json={"calibration": POSTED}).status_code == 201
    assert b.get("/sensors/A17/range-calibration").status_code == 404
    planted = {**POSTED, "matrix_g_per_fs": [[1000, 0, 0], [0, 1000, 0], [0, 0, 1000]]}
    assert (
        b.post("/sensors/A17/range-calibration", json={"calibration": planted}).status_code == 201
    )
    mine = a.get("/sensors/A17/range-calibration").json()["calibration"]
    assert mine["matrix_g_per_fs"][0][0] == 2  # B's planted x1000 matrix is B's alone
    assert [s["serial"] for s in a.get("/sensors").json()] == ["A17"]


def test_a_view_link_reaches_exactly_the_recordings_its_session_uses(client, two, board_wav):
    a, b = two
    used, other = _upload(a, board_wav, "used"), _upload(a, board_wav, "other")
    foreign = _upload(b, board_wav, "foreign")
    made = a.post("/sessions", json={"document": {"recordings": [used, foreign]}}).json()
    view = f"/api/s/{made['view_token']}/recordings"
    listed = client.get(view).json()
    assert [r["id"] for r in listed["items"]] == [used]  # B's take, named in the doc: no
    assert client.get(f"{view}/{used}").status_code == 200
    assert client.get(f"{view}/{used}/audio").content == board_wav.read_bytes()
    for rec in (other, foreign):
        assert client.get(f"{view}/{rec}").status_code == 404
        assert client.get(f"{view}/{rec}/audio").status_code == 404
    # read only: no route of the link changes or deletes a recording
    assert client.patch(f"{view}/{used}", json={"name": "x"}).status_code == 405
    assert client.delete(f"{view}/{used}").status_code == 405
    # a revoked or unknown link reaches nothing
    assert client.get(f"/api/s/{'y' * 43}/recordings").status_code == 404


def test_tokens_are_stored_hashed_and_redacted_in_logs(client, caplog):
    made = client.post("/api/workspaces", json={"name": "n"}).json()
    token = made["token"]
    assert len(token) >= 43  # 256 bits in base64url
    with client.app.state.sessions() as db:
        row = db.scalars(select(Workspace).where(Workspace.id == made["id"])).one()
    assert row.token_hash == hashlib.sha256(token.encode()).hexdigest()
    assert token not in redact(f'"GET /api/w/{token}/recordings HTTP/1.1" 200')
    with caplog.at_level(logging.INFO):
        logging.getLogger("uvicorn.access").info(
            '%s - "%s %s HTTP/%s" %d',
            "127.0.0.1:5",
            "GET",
            f"/api/w/{token}/recordings",
            "1.1",
            200,
        )
    assert token not in caplog.text and "/api/w/<redacted>/recordings" in caplog.text


def test_answers_carry_no_referrer_and_a_csp_without_framing(client, ws):
    r = ws.get("/recordings")
    assert r.headers["referrer-policy"] == "no-referrer"
    assert "frame-ancestors 'none'" in r.headers["content-security-policy"]
    assert r.headers["x-frame-options"] == "DENY"
    page = client.get("/")
    assert "frame-ancestors 'none'" in page.headers["content-security-policy"]
    assert "script-src 'self'" in page.headers["content-security-policy"]


def test_a_strange_host_name_is_refused(client):
    r = client.get("/api/health", headers={"Host": "evil.example"})
    assert r.status_code == 421
    assert "ACCMOCAP_ALLOWED_HOSTS" in r.json()["detail"]
    assert client.get("/api/health", headers={"Host": "localhost:8000"}).status_code == 200


def test_quotas_per_workspace(client, settings, ws):
    settings.workspace_max_sessions = 2
    settings.workspace_max_open_uploads = 2
    for _ in range(2):
        assert ws.post("/sessions", json={}).status_code == 201
    r = ws.post("/sessions", json={})
    assert r.status_code == 507 and "2 sessions" in r.json()["detail"]
    tus = {"Tus-Resumable": "1.0.0", "Upload-Defer-Length": "1"}
    for _ in range(2):
        assert ws.post("/uploads", headers=tus).status_code == 201
    r = ws.post("/uploads", headers=tus)
    assert r.status_code == 429 and "unfinished uploads" in r.json()["detail"]
    other = new_workspace(client)
    assert other.post("/uploads", headers=tus).status_code == 201  # a quota per workspace
    settings.min_free_disk_bytes = 1 << 60
    r = other.post("/uploads", headers=tus)
    assert r.status_code == 507 and "free" in r.json()["detail"]


def test_the_demo_cannot_be_poisoned_by_look_alikes_or_planted_calibrations(client, two):
    """Demo recordings are the server's (its demo workspace, no token), found by content hash;
    a same-named, same-sized upload and a planted calibration for a demo serial change
    nothing for the next visitor."""
    from urllib.parse import quote

    from tests.conftest import REPO

    attacker, visitor = two
    demo_dir = REPO / "fixtures" / "demo"
    wave = (demo_dir / "wave.wav").read_bytes()
    fake = bytearray(wave)
    fake[-1000:] = b"\x7f" * 1000  # same name, same size, other content
    look = attacker.post(
        f"/recordings?name={quote('Demo: arm wave (slow motion)')}",
        content=bytes(fake),
        headers=WAV,
    ).json()["id"]
    attacker.post("/sensors/demo-1/range-calibration", json={"calibration": POSTED})
    made = visitor.post("/demo", json={}).json()
    assert look not in made["recording_ids"]
    view = f"/api/s/{made['view_token']}"
    assert client.get(f"{view}/recordings/{look}").status_code == 404
    listed = client.get(f"{view}/recordings").json()["items"]
    assert len(listed) == 2 and all(r["id"] in made["recording_ids"] for r in listed)
    cal = client.get(f"{view}/sensors/demo-1/range-calibration").json()
    assert cal["calibration"]["matrix_g_per_fs"] != POSTED["matrix_g_per_fs"]  # the demo's own
    again = attacker.post("/demo", json={}).json()
    assert again["recording_ids"] == made["recording_ids"]  # the same server-owned takes
