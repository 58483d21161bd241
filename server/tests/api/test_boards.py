"""Boards (issue 12 item 1) and the board profiles stored beside them (issue 9 item 3)."""

from __future__ import annotations

import json

from accmocap.board_profile import boards_dir
from tests.conftest import new_workspace

WAV = {"Content-Type": "audio/wav"}
SERIALS = {"s1": "A1", "s2": "A2", "s3": "A3", "s4": "A4", "s5": "A5"}


def _profile() -> dict:
    return json.loads((boards_dir() / "accmocap-v1.json").read_text())


# -- board profiles --------------------------------------------------------------------------
def test_a_board_profile_is_stored_listed_and_read_back(client, ws):
    profile = _profile()
    r = ws.post("/board-profiles", json=profile)
    assert r.status_code == 201, r.text
    stored = r.json()
    assert stored["profile"]["reference_volts"] == 1.2
    assert stored["profile"]["name"] == "accmocap-v1"
    mine = ws.post("/board-profiles", json=profile | {"name": "mid", "reference_volts": 1.65})
    listed = [b["id"] for b in ws.get("/board-profiles").json()["items"]]
    assert stored["id"] in listed and mine.json()["id"] in listed
    back = ws.get(f"/board-profiles/{stored['id']}").json()
    assert back == stored


def test_a_bad_profile_is_refused_with_what_is_wrong(client, ws):
    bad = {"name": "x", "supply_volts": 3.3, "reference_volts": 4.0, "sensor_volts_per_g": 0.3}
    r = ws.post("/board-profiles", json=bad)
    assert r.status_code == 422
    assert "reference_volts" in r.json()["detail"]
    assert ws.get("/board-profiles/" + "0" * 32).status_code == 404
    r = ws.post("/boards", json={"name": "b", "profile": bad})
    assert r.status_code == 422 and "reference_volts" in r.json()["detail"]
    assert ws.get("/boards").json()["items"] == []


def test_a_board_profile_is_only_reached_through_its_workspace(client, ws):
    stored = ws.post("/board-profiles", json=_profile()).json()
    other = client.post("/api/workspaces", json={"name": "other"}).json()["token"]
    assert client.get(f"/api/w/{other}/board-profiles/{stored['id']}").status_code == 404
    assert client.get(f"/api/w/{other}/board-profiles").json()["items"] == []
    r = client.post(f"/api/w/{other}/boards", json={"name": "b", "profile_id": stored["id"]})
    assert r.status_code == 404
    assert client.get("/api/boards").status_code == 404


# -- boards ----------------------------------------------------------------------------------
def test_a_board_is_made_renamed_given_serials_and_a_profile_and_deleted(client, ws):
    r = ws.post("/boards", json={"name": "Blue board"})
    assert r.status_code == 201, r.text
    board = r.json()
    assert r.headers["Location"] == f"/api/w/{ws.token}/boards/{board['id']}"
    assert board["sensors"] == dict.fromkeys(SERIALS)
    assert [p["position"] for p in board["positions"]] == ["s1", "s2", "s3", "s4", "s5"]
    assert board["profile"] is None and board["recordings"] == 0

    r = ws.patch(f"/boards/{board['id']}", json={"name": "Red board", "sensors": SERIALS})
    assert r.status_code == 200, r.text
    assert r.json()["name"] == "Red board" and r.json()["sensors"] == SERIALS
    r = ws.patch(f"/boards/{board['id']}", json={"profile": _profile()})
    assert r.json()["profile"]["reference_volts"] == 1.2
    assert r.json()["name"] == "Red board" and r.json()["sensors"] == SERIALS  # kept
    profile_id = r.json()["profile_id"]
    assert ws.get(f"/board-profiles/{profile_id}").status_code == 200
    r = ws.patch(f"/boards/{board['id']}", json={"profile": None})
    assert r.json()["profile"] is None and r.json()["profile_id"] is None
    r = ws.patch(f"/boards/{board['id']}", json={"profile_id": profile_id})
    assert r.json()["profile_id"] == profile_id

    assert [b["name"] for b in ws.get("/boards").json()["items"]] == ["Red board"]
    assert ws.delete(f"/boards/{board['id']}").status_code == 204
    assert ws.get(f"/boards/{board['id']}").status_code == 404
    assert ws.get("/boards").json()["items"] == []
    assert ws.get(f"/board-profiles/{profile_id}").status_code == 200  # the profile stays


def test_a_board_shows_the_range_calibration_of_each_of_its_sensors(client, ws):
    board = ws.post("/boards", json={"name": "b", "sensors": SERIALS}).json()
    cal = {"offset_fs": [0, 0, 0], "matrix_g_per_fs": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
    r = ws.post("/sensors/A3/range-calibration", json={"calibration": cal})
    assert r.status_code in (200, 201), r.text
    positions = ws.get(f"/boards/{board['id']}").json()["positions"]
    assert [p["range_calibration_id"] is not None for p in positions] == [
        False,
        False,
        True,
        False,
        False,
    ]
    assert positions[2]["serial"] == "A3" and positions[2]["calibrated_at"]


def test_a_recording_knows_its_serials_from_its_board_and_its_own_override(client, ws, board_wav):
    board = ws.post("/boards", json={"name": "b", "sensors": SERIALS}).json()
    r = ws.post(
        "/recordings",
        params={"board": board["id"], "sensors": ",X2"},
        content=board_wav.read_bytes(),
        headers=WAV,
    )
    assert r.status_code == 201, r.text
    rec = r.json()
    assert rec["board_id"] == board["id"]
    assert rec["sensors"] == SERIALS | {"s2": "X2"}  # its own s2 wins
    assert ws.get(f"/boards/{board['id']}").json()["recordings"] == 1
    # the board learns a new serial: the recording follows
    ws.patch(f"/boards/{board['id']}", json={"sensors": SERIALS | {"s5": "B5"}})
    assert ws.get(f"/recordings/{rec['id']}").json()["sensors"]["s5"] == "B5"
    listed = ws.get("/recordings").json()["items"][0]
    assert listed["sensors"] == SERIALS | {"s2": "X2", "s5": "B5"}
    # deleting the board leaves the recording its serials
    assert ws.delete(f"/boards/{board['id']}").status_code == 204
    after = ws.get(f"/recordings/{rec['id']}").json()
    assert after["board_id"] is None
    assert after["sensors"] == SERIALS | {"s2": "X2", "s5": "B5"}


def test_a_recording_is_given_a_board_later_and_an_unknown_board_is_refused(client, ws, board_wav):
    rec = ws.post("/recordings", content=board_wav.read_bytes(), headers=WAV).json()
    assert rec["board_id"] is None and rec["sensors"] == dict.fromkeys(SERIALS)
    board = ws.post("/boards", json={"name": "b", "sensors": SERIALS}).json()
    r = ws.patch(f"/recordings/{rec['id']}", json={"board_id": board["id"]})
    assert r.status_code == 200 and r.json()["sensors"] == SERIALS
    r = ws.patch(f"/recordings/{rec['id']}", json={"board_id": None})
    assert r.json()["board_id"] is None and r.json()["sensors"] == dict.fromkeys(SERIALS)
    assert ws.patch(f"/recordings/{rec['id']}", json={"board_id": "0" * 32}).status_code == 404
    r = ws.post(
        "/recordings", params={"board": "0" * 32}, content=board_wav.read_bytes(), headers=WAV
    )
    assert r.status_code == 422 and "not a board of this workspace" in r.json()["detail"]


def test_a_board_is_only_reached_through_its_workspace(client, ws, board_wav):
    board = ws.post("/boards", json={"name": "b", "sensors": SERIALS}).json()
    other = client.post("/api/workspaces", json={"name": "other"}).json()["token"]
    assert client.get(f"/api/w/{other}/boards/{board['id']}").status_code == 404
    assert (
        client.patch(f"/api/w/{other}/boards/{board['id']}", json={"name": "x"}).status_code == 404
    )
    assert client.delete(f"/api/w/{other}/boards/{board['id']}").status_code == 404
    r = client.post(
        f"/api/w/{other}/recordings",
        params={"board": board["id"]},
        content=board_wav.read_bytes(),
        headers=WAV,
    )
    assert r.status_code == 422
    assert ws.get(f"/boards/{board['id']}").json()["name"] == "b"


def test_a_session_names_its_board_and_its_takes_inherit_it(client, ws, board_wav):
    board = ws.post("/boards", json={"name": "b", "sensors": SERIALS}).json()
    own = ws.post("/boards", json={"name": "own", "sensors": SERIALS | {"s1": "Z"}}).json()
    first = ws.post("/recordings", content=board_wav.read_bytes(), headers=WAV).json()
    second = ws.post("/recordings", content=board_wav.read_bytes(), headers=WAV).json()
    kept = ws.post(
        "/recordings", params={"board": own["id"]}, content=board_wav.read_bytes(), headers=WAV
    ).json()
    doc = {"board": board["id"], "takes": [{"recording_id": first["id"], "role": "range_sweep"}]}
    made = ws.post("/sessions", json={"document": doc})
    assert made.status_code == 201, made.text
    assert ws.get(f"/recordings/{first['id']}").json()["board_id"] == board["id"]
    assert ws.get(f"/recordings/{second['id']}").json()["board_id"] is None

    token = made.json()["edit_token"]
    session = client.get(f"/api/s/{token}").json()
    assert session["document"]["board"] == board["id"]
    doc = session["document"]
    doc["takes"] += [{"recording_id": second["id"]}, {"recording_id": kept["id"]}]
    r = client.put(f"/api/s/{token}", json={"document": doc}, headers={"If-Match": '"1"'})
    assert r.status_code == 200, r.text
    assert ws.get(f"/recordings/{second['id']}").json()["sensors"] == SERIALS  # inherited
    assert ws.get(f"/recordings/{kept['id']}").json()["board_id"] == own["id"]  # had its own
    # a session link lists its workspace's boards (to choose one) and an edit link adds one
    listed = client.get(f"/api/s/{token}/boards").json()["items"]
    assert sorted(b["name"] for b in listed) == ["b", "own"]
    view = made.json()["view_token"]
    assert client.post(f"/api/s/{view}/workspace/boards", json={"name": "v"}).status_code == 403
    r = client.post(f"/api/s/{token}/workspace/boards", json={"name": "third"})
    assert r.status_code == 201 and len(ws.get("/boards").json()["items"]) == 3


def test_an_edit_link_alone_makes_and_edits_a_board_of_its_sessions_workspace(
    client, ws, board_wav
):
    """The session page's "New board…" and "Edit board" through an edit link: the board is
    made, and changed, in the session's workspace, whichever workspace the holder's browser
    has; another workspace's board is 404 (unchanged), a view link 403 with a sentence, a
    revoked link 404."""
    made = ws.post("/sessions", json={"document": {"name": "s"}}).json()
    edit, view = made["edit_token"], made["view_token"]
    guest_own = new_workspace(client, "guest's own")
    theirs = guest_own.post("/boards", json={"name": "guest's board"}).json()
    base = f"/api/s/{edit}/workspace/boards"

    r = client.post(base, json={"name": "by link", "sensors": {"s1": "L1"}})
    assert r.status_code == 201, r.text
    assert r.headers["Cache-Control"] == "no-store"
    board = r.json()
    assert [b["name"] for b in ws.get("/boards").json()["items"]] == ["by link"]
    assert guest_own.get("/boards").json()["items"] == [theirs]  # not the holder's own

    rec = ws.post(
        "/recordings", params={"board": board["id"]}, content=board_wav.read_bytes(), headers=WAV
    ).json()
    r = client.patch(f"{base}/{board['id']}", json={"name": "renamed", "sensors": SERIALS})
    assert r.status_code == 200, r.text
    assert r.json()["name"] == "renamed" and r.json()["sensors"] == SERIALS
    assert r.json()["recordings"] == 1
    seen = ws.get(f"/boards/{board['id']}").json()
    assert seen["name"] == "renamed" and seen["sensors"] == SERIALS
    assert ws.get(f"/recordings/{rec['id']}").json()["sensors"] == SERIALS  # from its board
    # a profile given through the link is stored in the session's workspace
    r = client.patch(f"{base}/{board['id']}", json={"profile": _profile()})
    assert r.status_code == 200 and r.json()["profile"]["name"] == "accmocap-v1"
    assert len(ws.get("/board-profiles").json()["items"]) == 1
    assert guest_own.get("/board-profiles").json()["items"] == []

    # another workspace's board (the holder's own, say) is not the session's: 404, unchanged
    r = client.patch(f"{base}/{theirs['id']}", json={"name": "taken"})
    assert r.status_code == 404 and "no board" in r.json()["detail"]
    assert guest_own.get(f"/boards/{theirs['id']}").json()["name"] == "guest's board"
    # nor another workspace's profile
    their_profile = guest_own.post("/board-profiles", json=_profile()).json()
    r = client.patch(f"{base}/{board['id']}", json={"profile_id": their_profile["id"]})
    assert r.status_code == 404
    # a view link may not, and says why and what to do
    for call in (
        client.post(f"/api/s/{view}/workspace/boards", json={"name": "v"}),
        client.patch(f"/api/s/{view}/workspace/boards/{board['id']}", json={"name": "v"}),
    ):
        assert call.status_code == 403
        detail = call.json()["detail"]
        assert "view link" in detail and "boards" in detail and detail.endswith("edit link")
    assert ws.get(f"/boards/{board['id']}").json()["name"] == "renamed"
    # a revoked edit link, or an unknown one, is unknown
    minted = client.post(f"/api/s/{edit}/links", json={"access": "edit", "label": "g"}).json()
    assert client.delete(f"/api/s/{edit}/links/{minted['id']}").status_code == 204
    for token in (minted["token"], "x" * 32):
        r = client.patch(f"/api/s/{token}/workspace/boards/{board['id']}", json={"name": "r"})
        assert r.status_code == 404 and "revoked" in r.json()["detail"]
        assert (
            client.post(f"/api/s/{token}/workspace/boards", json={"name": "r"}).status_code == 404
        )
    assert len(ws.get("/boards").json()["items"]) == 1
    assert ws.get(f"/boards/{board['id']}").json()["name"] == "renamed"
    # a name is still needed
    r = client.patch(f"{base}/{board['id']}", json={"name": None})
    assert r.status_code == 422
