"""Board profiles stored on the server beside the range calibrations (issue 9 item 3)."""

from __future__ import annotations

import json

from accmocap.board_profile import boards_dir


def test_a_board_profile_is_stored_listed_and_read_back(client, ws):
    profile = json.loads((boards_dir() / "accmocap-v1.json").read_text())
    r = ws.post("/boards", json=profile)
    assert r.status_code == 201, r.text
    stored = r.json()
    assert stored["profile"]["reference_volts"] == 1.2
    assert stored["profile"]["name"] == "accmocap-v1"
    mine = ws.post("/boards", json=profile | {"name": "mid", "reference_volts": 1.65})
    listed = [b["id"] for b in ws.get("/boards").json()["items"]]
    assert stored["id"] in listed and mine.json()["id"] in listed
    back = ws.get(f"/boards/{stored['id']}").json()
    assert back == stored


def test_a_bad_profile_is_refused_with_what_is_wrong(client, ws):
    r = ws.post(
        "/boards",
        json={"name": "x", "supply_volts": 3.3, "reference_volts": 4.0, "sensor_volts_per_g": 0.3},
    )
    assert r.status_code == 422
    assert "reference_volts" in r.json()["detail"]
    assert ws.get("/boards/" + "0" * 32).status_code == 404


def test_a_board_profile_is_only_reached_through_its_workspace(client, ws):
    profile = json.loads((boards_dir() / "accmocap-v1.json").read_text())
    stored = ws.post("/boards", json=profile).json()
    other = client.post("/api/workspaces", json={"name": "other"}).json()["token"]
    assert client.get(f"/api/w/{other}/boards/{stored['id']}").status_code == 404
    assert client.get(f"/api/w/{other}/boards").json()["items"] == []
    assert client.get("/api/boards").status_code == 404
