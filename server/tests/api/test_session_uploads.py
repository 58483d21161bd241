"""Takes added through a session's edit link (/api/s/{token}/uploads, tus as a workspace's):
the recording lands in the session's workspace, so every holder of the session's links sees
it; a view link is refused (403, with a sentence), a revoked edit link is unknown (404)."""

from __future__ import annotations

import base64

import pytest
from tests.conftest import new_workspace

TUS = {"Tus-Resumable": "1.0.0"}
CHUNK = {**TUS, "Content-Type": "application/offset+octet-stream"}
DOC = {
    "version": 1,
    "name": "shared take",
    "rig": {"bones": [{"name": "upper_arm_l", "length_m": 0.3}]},
    "twist_keys": [],
    "takes": [],
}


def meta(**kv: str) -> str:
    return ",".join(f"{k} {base64.b64encode(v.encode()).decode()}" for k, v in kv.items())


@pytest.fixture
def owner(client):
    return new_workspace(client, "owner's")


@pytest.fixture
def session(owner):
    r = owner.post("/sessions", json={"document": DOC})
    assert r.status_code == 201
    return r.json()


def upload(client, token: str, body: bytes, chunk: int = 40_000) -> str:
    """A tus upload through a session link in pieces; the recording id it became."""
    r = client.post(
        f"/api/s/{token}/uploads",
        headers={
            **TUS,
            "Upload-Length": str(len(body)),
            "Upload-Metadata": meta(filename="guest.wav", sensors="S1,S2,S3,S4,S5"),
        },
    )
    assert r.status_code == 201, r.text
    loc = r.headers["Location"]
    assert loc.startswith(f"/api/s/{token}/uploads/")
    assert client.head(loc, headers=TUS).headers["Upload-Offset"] == "0"
    offset = 0
    while offset < len(body):
        piece = body[offset : offset + chunk]
        r = client.patch(loc, content=piece, headers={**CHUNK, "Upload-Offset": str(offset)})
        assert r.status_code == 204, r.text
        offset += len(piece)
    assert client.get(loc).json()["recording_id"] == r.headers["Accmocap-Recording-Id"]
    return r.headers["Accmocap-Recording-Id"]


def test_an_edit_links_take_lands_in_the_sessions_workspace(client, owner, session, board_wav):
    guest_own = new_workspace(client, "guest's own")  # the browser of the edit link's holder
    body = board_wav.read_bytes()
    rec_id = upload(client, session["edit_token"], body)
    # the owner's workspace has it, the guest's browser's own does not
    assert owner.get(f"/recordings/{rec_id}").status_code == 200
    assert guest_own.get(f"/recordings/{rec_id}").status_code == 404
    assert [r["id"] for r in guest_own.get("/recordings").json()["items"]] == []
    # the edit link lists the session's workspace's recordings (what it may add)
    listed = client.get(f"/api/s/{session['edit_token']}/workspace/recordings")
    assert listed.status_code == 200 and listed.headers["Cache-Control"] == "no-store"
    assert [r["id"] for r in listed.json()["items"]] == [rec_id] and listed.json()["count"] == 1
    # added to the document, another holder's link (the view link) reads and plays it
    put = client.put(
        f"/api/s/{session['edit_token']}",
        json={"document": {**DOC, "takes": [{"recording_id": rec_id, "role": "motion"}]}},
        headers={"If-Match": '"1"'},
    )
    assert put.status_code == 200, put.text
    view = session["view_token"]
    seen = client.get(f"/api/s/{view}/recordings")
    assert [r["id"] for r in seen.json()["items"]] == [rec_id]
    assert client.get(f"/api/s/{view}/recordings/{rec_id}").json()["name"] == "guest.wav"
    assert client.get(f"/api/s/{view}/recordings/{rec_id}/audio").content == body


def test_a_live_take_with_deferred_length_through_the_edit_link(client, owner, session, board_wav):
    body = board_wav.read_bytes()
    tok = session["edit_token"]
    r = client.post(
        f"/api/s/{tok}/uploads",
        headers={**TUS, "Upload-Defer-Length": "1", "Upload-Metadata": meta(name="live")},
    )
    assert r.status_code == 201, r.text
    loc = r.headers["Location"]
    half = len(body) // 2
    r = client.patch(loc, content=body[:half], headers={**CHUNK, "Upload-Offset": "0"})
    assert r.status_code == 204 and "Accmocap-Recording-Id" not in r.headers
    r = client.patch(
        loc,
        content=body[half:],
        headers={**CHUNK, "Upload-Offset": str(half), "Upload-Length": str(len(body))},
    )
    assert r.status_code == 204, r.text
    assert owner.get(f"/recordings/{r.headers['Accmocap-Recording-Id']}").json()["name"] == "live"


def test_a_view_link_cannot_upload_or_list(client, owner, session):
    view = session["view_token"]
    r = client.post(f"/api/s/{view}/uploads", headers={**TUS, "Upload-Length": "100"})
    assert r.status_code == 403
    assert "view link" in r.json()["detail"] and r.json()["detail"].endswith("edit link")
    assert client.get(f"/api/s/{view}/workspace/recordings").status_code == 403
    # nor reach an upload the edit link started
    loc = client.post(
        f"/api/s/{session['edit_token']}/uploads", headers={**TUS, "Upload-Length": "100"}
    ).headers["Location"]
    upload_id = loc.rsplit("/", 1)[1]
    r = client.patch(
        f"/api/s/{view}/uploads/{upload_id}",
        content=b"x" * 10,
        headers={**CHUNK, "Upload-Offset": "0"},
    )
    assert r.status_code == 403
    assert client.head(loc, headers=TUS).headers["Upload-Offset"] == "0"
    with client.app.state.sessions() as db:
        from accmocap.storage.models import Upload

        assert db.query(Upload).count() == 1  # the view link made none


def test_a_revoked_edit_link_is_refused(client, owner, session):
    tok = session["edit_token"]
    minted = client.post(f"/api/s/{tok}/links", json={"access": "edit", "label": "guest"})
    assert minted.status_code == 201
    guest = minted.json()["token"]
    loc = client.post(f"/api/s/{guest}/uploads", headers={**TUS, "Upload-Length": "100"}).headers[
        "Location"
    ]
    assert client.delete(f"/api/s/{tok}/links/{minted.json()['id']}").status_code == 204
    r = client.post(f"/api/s/{guest}/uploads", headers={**TUS, "Upload-Length": "100"})
    assert r.status_code == 404 and "revoked" in r.json()["detail"]
    r = client.patch(loc, content=b"x" * 10, headers={**CHUNK, "Upload-Offset": "0"})
    assert r.status_code == 404
    assert client.get(f"/api/s/{guest}/workspace/recordings").status_code == 404


def test_an_upload_is_reached_only_through_its_own_sessions_links(client, owner, session):
    other = owner.post("/sessions", json={"document": DOC}).json()
    stranger = new_workspace(client).post("/sessions", json={"document": DOC}).json()
    loc = client.post(
        f"/api/s/{session['edit_token']}/uploads", headers={**TUS, "Upload-Length": "100"}
    ).headers["Location"]
    upload_id = loc.rsplit("/", 1)[1]
    # the same workspace's other session may (it is the workspace's upload), a stranger may not
    assert (
        client.head(f"/api/s/{other['edit_token']}/uploads/{upload_id}", headers=TUS).status_code
        == 200
    )
    r = client.head(f"/api/s/{stranger['edit_token']}/uploads/{upload_id}", headers=TUS)
    assert r.status_code == 404
    # the workspace route still reaches it (same workspace)
    assert owner.head(f"/uploads/{upload_id}", headers=TUS).status_code == 200
    r = client.delete(f"/api/s/{session['edit_token']}/uploads/{upload_id}", headers=TUS)
    assert r.status_code == 204
    assert owner.get(f"/uploads/{upload_id}").status_code == 404


def test_an_edit_link_renames_its_sessions_takes_and_a_view_link_cannot(
    client, owner, session, board_wav
):
    """The Takes panel's rename, for whoever holds only the edit link: the name changes in the
    session's workspace (the owner sees it); a view link is 403, a stranger's recording 404."""
    edit, view = session["edit_token"], session["view_token"]
    rec_id = upload(client, edit, board_wav.read_bytes())
    r = client.patch(f"/api/s/{edit}/workspace/recordings/{rec_id}", json={"name": "take 3"})
    assert r.status_code == 200, r.text
    assert r.json()["name"] == "take 3"
    assert owner.get(f"/recordings/{rec_id}").json()["name"] == "take 3"
    r = client.patch(f"/api/s/{view}/workspace/recordings/{rec_id}", json={"name": "x"})
    assert r.status_code == 403
    r = client.patch(f"/api/s/{edit}/workspace/recordings/{rec_id}", json={"board_id": None})
    assert r.status_code == 422  # a rename only: the board has its own route (below)
    # a recording of another workspace is not reached through this session's edit link
    other = new_workspace(client, "stranger's")
    theirs = other.post("/sessions", json={"document": DOC}).json()
    their_rec = upload(client, theirs["edit_token"], board_wav.read_bytes())
    r = client.patch(f"/api/s/{edit}/workspace/recordings/{their_rec}", json={"name": "x"})
    assert r.status_code == 404
    assert other.get(f"/recordings/{their_rec}").json()["name"] != "x"


def test_an_edit_link_sets_the_board_of_its_sessions_take(client, owner, session, board_wav):
    """Someone holding only the edit link chooses the board of a take they added: one of the
    session's workspace's boards (the owner sees it set, with the board's serials); another
    workspace's board is 404, as is another workspace's recording; a view link is 403."""
    edit, view = session["edit_token"], session["view_token"]
    guest_own = new_workspace(client, "guest's own")
    mine = owner.post(
        "/boards", json={"name": "owner's board", "sensors": {"s1": "A1", "s2": "A2"}}
    ).json()
    theirs = guest_own.post("/boards", json={"name": "guest's board"}).json()
    rec_id = upload(client, edit, board_wav.read_bytes())
    # the board list the chooser reads through the edit link: the session's workspace's only
    listed = client.get(f"/api/s/{edit}/boards")
    assert listed.status_code == 200 and listed.headers["Cache-Control"] == "no-store"
    assert [b["name"] for b in listed.json()["items"]] == ["owner's board"]

    r = client.put(
        f"/api/s/{edit}/workspace/recordings/{rec_id}/board", json={"board_id": mine["id"]}
    )
    assert r.status_code == 200, r.text
    assert r.headers["Cache-Control"] == "no-store"
    assert r.json()["board_id"] == mine["id"]
    seen = owner.get(f"/recordings/{rec_id}").json()
    assert seen["board_id"] == mine["id"]
    # the upload named its own serials at every position: they stay, as the owner's PATCH keeps
    assert seen["sensors"]["s1"] == "S1"
    assert owner.get(f"/boards/{mine['id']}").json()["recordings"] == 1

    # a board of the holder's own browser's workspace is not the session's: refused, unchanged
    r = client.put(
        f"/api/s/{edit}/workspace/recordings/{rec_id}/board", json={"board_id": theirs["id"]}
    )
    assert r.status_code == 404 and "no board" in r.json()["detail"]
    assert owner.get(f"/recordings/{rec_id}").json()["board_id"] == mine["id"]
    # a view link may not, and says why
    r = client.put(f"/api/s/{view}/workspace/recordings/{rec_id}/board", json={"board_id": None})
    assert r.status_code == 403
    assert "view link" in r.json()["detail"] and r.json()["detail"].endswith("edit link")
    assert owner.get(f"/recordings/{rec_id}").json()["board_id"] == mine["id"]
    # a recording of another workspace is not reached through this session's edit link
    stranger = new_workspace(client, "stranger's")
    their_session = stranger.post("/sessions", json={"document": DOC}).json()
    their_rec = upload(client, their_session["edit_token"], board_wav.read_bytes())
    r = client.put(
        f"/api/s/{edit}/workspace/recordings/{their_rec}/board", json={"board_id": mine["id"]}
    )
    assert r.status_code == 404
    assert stranger.get(f"/recordings/{their_rec}").json()["board_id"] is None
    # none: the take no longer names a board; the field must be given
    r = client.put(f"/api/s/{edit}/workspace/recordings/{rec_id}/board", json={"board_id": None})
    assert r.status_code == 200 and r.json()["board_id"] is None
    # a revoked edit link is unknown
    minted = client.post(f"/api/s/{edit}/links", json={"access": "edit", "label": "guest"}).json()
    assert client.delete(f"/api/s/{edit}/links/{minted['id']}").status_code == 204
    r = client.put(
        f"/api/s/{minted['token']}/workspace/recordings/{rec_id}/board",
        json={"board_id": mine["id"]},
    )
    assert r.status_code == 404 and "revoked" in r.json()["detail"]
    assert owner.get(f"/recordings/{rec_id}").json()["board_id"] is None
    assert (
        client.put(f"/api/s/{edit}/workspace/recordings/{rec_id}/board", json={}).status_code == 422
    )


def test_an_edit_link_reads_a_take_of_its_workspace_the_session_does_not_hold_yet(
    client, owner, session, board_wav
):
    """A live take's status before the autosave puts it in the document: through the edit link
    (the session's workspace), never the holder's own browser's workspace; a view link is 403,
    a revoked link 404, another workspace's recording 404."""
    edit, view = session["edit_token"], session["view_token"]
    rec_id = upload(client, edit, board_wav.read_bytes())
    # not in the saved document: the session's own recordings route does not know it
    assert client.get(f"/api/s/{edit}/recordings/{rec_id}").status_code == 404
    r = client.get(f"/api/s/{edit}/workspace/recordings/{rec_id}")
    assert r.status_code == 200, r.text
    assert r.headers["Cache-Control"] == "no-store"
    assert r.json()["id"] == rec_id and r.json()["status"] == "queued"
    assert r.json()["name"] == "guest.wav"
    assert client.get(f"/api/s/{view}/workspace/recordings/{rec_id}").status_code == 403
    stranger = new_workspace(client, "stranger's")
    their_session = stranger.post("/sessions", json={"document": DOC}).json()
    their_rec = upload(client, their_session["edit_token"], board_wav.read_bytes())
    assert client.get(f"/api/s/{edit}/workspace/recordings/{their_rec}").status_code == 404
    minted = client.post(f"/api/s/{edit}/links", json={"access": "edit", "label": "guest"}).json()
    guest = minted["token"]
    assert client.get(f"/api/s/{guest}/workspace/recordings/{rec_id}").status_code == 200
    assert client.delete(f"/api/s/{edit}/links/{minted['id']}").status_code == 204
    assert client.get(f"/api/s/{guest}/workspace/recordings/{rec_id}").status_code == 404
