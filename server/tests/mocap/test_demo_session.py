"""The demo session (issue 6): offered on first start, made from the simulator's recordings,
decoded by the ordinary worker, and solved from its stored calibrations to the truth."""

from __future__ import annotations

import json

import numpy as np
import pytest
from accmocap.mocap import global_from_limb, limb_reading
from tests.conftest import REPO

DEMO = json.loads((REPO / "fixtures" / "demo" / "demo.json").read_text())


@pytest.fixture(params=["sqlite"])
def db_url(request, tmp_path):  # the demo route is storage-agnostic: SQLite is enough here
    return None


def test_first_start_offers_the_demo_and_a_session_is_made(client, ws, worker):
    info = ws.get("/demo").json()
    assert info["available"] and info["first_start"]
    r = ws.post("/demo", json={})
    assert r.status_code == 201, r.text
    made = r.json()
    assert ws.get("/demo").json()["first_start"] is False
    session = client.get(f"/api/s/{made['edit_token']}").json()
    doc = session["document"]
    assert session["access"] == "edit" and doc["demo"] is True
    assert doc["version"] == 1
    assert [t["recording_id"] for t in doc["takes"]] == made["recording_ids"]
    assert [t["role"] for t in doc["takes"]] == ["mounting_calibration", "motion"]
    assert set(doc["mounting_calibrations"]) == {b["name"] for b in doc["rig"]["bones"]}
    assert client.get(f"/api/s/{made['view_token']}").json()["access"] == "view"

    # a second demo session reuses the recordings (decoded once)
    again = ws.post("/demo", json={}).json()
    assert again["recording_ids"] == made["recording_ids"]
    assert again["edit_token"] != made["edit_token"]

    # decode both and solve the wave from the session's own calibrations
    while worker.run_once():
        pass
    wave_id = doc["active_take"]
    assert wave_id == made["recording_ids"][1]
    # the demo's recordings are the server's: the session's links reach them, read only;
    # the workspace's own list does not hold them
    assert ws.get(f"/recordings/{wave_id}").status_code == 404
    view = f"/api/s/{made['view_token']}/recordings"
    assert client.get(f"{view}/{wave_id}").json()["status"] == "done"
    csv = client.get(f"{view}/{wave_id}/frames.csv", params={"calibrated": 1}).text
    rows = np.loadtxt([ln for ln in csv.splitlines() if ln and ln[0] not in "t#"], delimiter=",")
    a_g = rows[:, 1:16].reshape(-1, 5, 3)
    assert np.median(np.abs(np.linalg.norm(a_g, axis=-1) - 1)) < 0.05  # range-calibrated, in g
    for k, bone in enumerate(doc["rig"]["bones"]):
        R_ls = np.asarray(doc["mounting_calibrations"][bone["name"]]["R_limb_from_sensor"])
        R = global_from_limb(limb_reading(R_ls, a_g[:, k]))
        assert np.all(np.isfinite(R))
    # at rest (the first second) the right arm hangs: its bone points down
    R_upper = global_from_limb(
        limb_reading(
            doc["mounting_calibrations"]["right_upper_arm"]["R_limb_from_sensor"], a_g[:30, 1]
        )
    )
    assert np.all(R_upper[:, 2, 0] < -0.95)


def test_demo_accuracy_recorded_by_make_demo():
    acc = DEMO["accuracy"]
    assert max(acc["mounting_error_deg"].values()) < 0.5
    assert acc["wave_inclination_error"]["right_upper_arm"]["mean_deg"] < 1.0
    assert acc["wave_inclination_error"]["right_forearm"]["mean_deg"] < 5.0


def test_demo_is_the_upper_body_template_and_its_torso_stands():
    """Issue 12: the demo's sensors sit on the wizard's template, and the torso calibrated from
    "Stand upright" stands in the wave (it came out upside down before)."""
    from accmocap.sim.templates import TEMPLATES

    doc = DEMO["document"]
    assert doc["rig"] == TEMPLATES["upper_body"].rig()
    torso = doc["mounting_calibrations"]["torso"]
    assert torso["expect_b"] == [-1.0, 0.0, 0.0]
    assert DEMO["accuracy"]["wave_inclination_error"]["torso"]["mean_deg"] < 1.0
