"""Board profiles stored on the server beside the range calibrations (issue 9 item 3)."""

from __future__ import annotations

import json

from accmocap.board_profile import boards_dir


def test_a_board_profile_is_stored_listed_and_read_back(client):
    profile = json.loads((boards_dir() / "accmocap-v1.json").read_text())
    r = client.post("/api/boards", json=profile)
    assert r.status_code == 201, r.text
    stored = r.json()
    assert stored["profile"]["reference_volts"] == 1.2
    assert stored["profile"]["name"] == "accmocap-v1"
    mine = client.post("/api/boards", json=profile | {"name": "mid", "reference_volts": 1.65})
    listed = [b["id"] for b in client.get("/api/boards").json()["items"]]
    assert stored["id"] in listed and mine.json()["id"] in listed
    back = client.get(f"/api/boards/{stored['id']}").json()
    assert back == stored


def test_a_bad_profile_is_refused_with_what_is_wrong(client):
    r = client.post(
        "/api/boards",
        json={"name": "x", "supply_volts": 3.3, "reference_volts": 4.0, "sensor_volts_per_g": 0.3},
    )
    assert r.status_code == 422
    assert "reference_volts" in r.json()["detail"]
    assert client.get("/api/boards/" + "0" * 32).status_code == 404
