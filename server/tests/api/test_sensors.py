"""Range calibrations per physical sensor: computed from a decoded sweep or posted, kept with
their history, and used (the newest) for frames in g."""

from __future__ import annotations

import numpy as np
import pytest
from accmocap.api.frames_binary import decode_frames
from accmocap.decode.result import read_frames_csv

WAV = {"Content-Type": "audio/wav"}
SERIALS = ["ACC-01", "ACC-02", "ACC-03", "ACC-04", "ACC-05"]


@pytest.fixture(scope="module")
def sweep_wav(tmp_path_factory, simulated_wav):
    path = tmp_path_factory.mktemp("sweep") / "sweep.wav"
    return simulated_wav(path, motion="sweep", profile="ideal", duration_s=40.0, seed=3)


@pytest.fixture
def sweep(ws, worker, sweep_wav):
    r = ws.post(
        "/recordings",
        content=sweep_wav.read_bytes(),
        headers=WAV,
        params={"sensors": ",".join(SERIALS)},
    )
    assert r.status_code == 201
    while worker.run_once():
        pass
    rec = ws.get(f"/recordings/{r.json()['id']}").json()
    assert rec["status"] == "done", rec["error"]
    return rec


def test_computed_from_a_sweep(client, ws, sweep):
    for serial in SERIALS:
        r = ws.post(f"/sensors/{serial}/range-calibration", json={"recording_id": sweep["id"]})
        assert r.status_code == 201, r.text
        cal = r.json()
        assert cal["serial"] == serial and cal["method"] == "ellipsoid"
        assert cal["source_recording_id"] == sweep["id"]
        assert cal["calibration"]["residual_mean_g"] < 0.05


def test_one_sweep_calibrates_every_serial_at_once(client, ws, sweep):
    ws.patch(
        f"/recordings/{sweep['id']}",
        json={"sensors": {"s1": "ACC-01", "s2": "ACC-02", "s4": "ACC-04"}},
    )
    r = ws.post("/sensors/range-calibrations", json={"recording_id": sweep["id"]})
    assert r.status_code == 201, r.text
    assert [c["serial"] for c in r.json()["items"]] == ["ACC-01", "ACC-02", "ACC-04"]
    assert ws.get("/sensors/ACC-03/range-calibration").status_code == 404
    latest = ws.get("/sensors/ACC-04/range-calibration").json()
    assert latest["calibration"]["source"]["position"] == "s4"
    ws.patch(f"/recordings/{sweep['id']}", json={"sensors": {}})
    r = ws.post("/sensors/range-calibrations", json={"recording_id": sweep["id"]})
    assert r.status_code == 422 and "no sensor serials" in r.json()["detail"]


def test_calibrated_frames_use_each_serials_newest_calibration(client, ws, sweep, tmp_path):
    rng = np.random.default_rng(0)
    expected_cal = {}
    for serial in SERIALS:
        for _ in range(2):  # the second one is the newest and must win
            cal = {
                "offset_fs": rng.normal(0, 0.05, 3).tolist(),
                "matrix_g_per_fs": (np.eye(3) * 3 + rng.normal(0, 0.1, (3, 3))).tolist(),
            }
            r = ws.post(f"/sensors/{serial}/range-calibration", json={"calibration": cal})
            assert r.status_code == 201, r.text
        expected_cal[serial] = cal
    raw = tmp_path / "raw.csv"
    raw.write_bytes(ws.get(f"/recordings/{sweep['id']}/frames.csv").content)
    t_raw, values, flags_raw = read_frames_csv(raw)
    r = ws.get(f"/recordings/{sweep['id']}/frames.csv", params={"calibrated": 1})
    assert r.status_code == 200
    path = tmp_path / "g.csv"
    path.write_bytes(r.content)
    t_g, values_g, flags = read_frames_csv(path)
    np.testing.assert_array_equal(t_g, t_raw)
    np.testing.assert_array_equal(flags, flags_raw)
    for k, serial in enumerate(SERIALS):
        cal = expected_cal[serial]
        want = (values[:, 3 * k : 3 * k + 3] - cal["offset_fs"]) @ np.array(
            cal["matrix_g_per_fs"]
        ).T
        np.testing.assert_allclose(values_g[:, 3 * k : 3 * k + 3], want, atol=2e-5)
    b = ws.get(f"/recordings/{sweep['id']}/frames.bin", params={"calibrated": "true"})
    _t2, values_b, _f, calibrated = decode_frames(b.content)
    assert calibrated
    np.testing.assert_allclose(values_b, values_g, atol=1e-5)


def test_calibrated_frames_need_every_serial_and_calibration(client, ws, sweep):
    r = ws.get(f"/recordings/{sweep['id']}/frames.csv", params={"calibrated": 1})
    assert r.status_code == 409 and "ACC-01" in r.json()["detail"]
    ws.patch(f"/recordings/{sweep['id']}", json={"sensors": {"s1": "ACC-01"}})
    r = ws.get(f"/recordings/{sweep['id']}/frames.csv", params={"calibrated": 1})
    assert r.status_code == 409 and "s2, s3, s4, s5" in r.json()["detail"]


POSTED = {"offset_fs": [0.01, -0.02, 0.0], "matrix_g_per_fs": [[3, 0, 0], [0, 3, 0], [0, 0, 3]]}


def test_posted_calibrations_keep_their_history(client, ws):
    first = ws.post(
        "/sensors/SN-9/range-calibration", json={"calibration": POSTED, "method": "minmax"}
    )
    assert first.status_code == 201, first.text
    second_cal = {**POSTED, "offset_fs": [0.0, 0.0, 0.0]}
    second = ws.post("/sensors/SN-9/range-calibration", json={"calibration": second_cal})
    latest = ws.get("/sensors/SN-9/range-calibration").json()
    assert latest["id"] == second.json()["id"]
    assert latest["calibration"]["offset_fs"] == [0.0, 0.0, 0.0]
    history = ws.get("/sensors/SN-9/range-calibration/history").json()
    assert [c["id"] for c in history["items"]] == [second.json()["id"], first.json()["id"]]
    sensors = ws.get("/sensors").json()
    assert sensors[0]["serial"] == "SN-9" and sensors[0]["calibrations"] == 2


@pytest.mark.parametrize(
    "body",
    [
        {},
        {"calibration": {"offset_fs": [1, 2]}},
        {"calibration": {"offset_fs": [0, 0, 0], "matrix_g_per_fs": "identity"}},
        {"calibration": POSTED, "recording_id": "x"},
        {"recording_id": "no-such-recording"},
    ],
)
def test_bad_calibrations_are_refused(client, ws, body):
    r = ws.post("/sensors/SN-1/range-calibration", json=body)
    assert r.status_code in (404, 422) and isinstance(r.json()["detail"], str)


def test_a_sensor_without_calibration_is_404(client, ws):
    r = ws.get("/sensors/NEVER/range-calibration")
    assert r.status_code == 404 and "no range calibration" in r.json()["detail"]


def test_a_sweep_that_covers_too_little_is_refused(client, ws, worker, board_wav):
    r = ws.post("/recordings", content=board_wav.read_bytes(), headers=WAV)
    while worker.run_once():
        pass
    r = ws.post(
        "/sensors/SN-2/range-calibration",
        json={"recording_id": r.json()["id"], "position": "s2"},
    )
    assert r.status_code == 422 and "sensor" in r.json()["detail"]


def test_a_calibration_is_not_applied_to_frames_decoded_with_the_other_polarity(ws, sweep):
    """It keeps the polarity its sweep was decoded with; the other would mirror the sensor."""
    for serial in SERIALS:
        r = ws.post(f"/sensors/{serial}/range-calibration", json={"recording_id": sweep["id"]})
        assert r.json()["calibration"]["data_polarity"] == sweep["report"]["data_polarity"]
    flipped = dict(r.json()["calibration"], data_polarity="inverted")
    ws.post(f"/sensors/{SERIALS[-1]}/range-calibration", json={"calibration": flipped})
    r = ws.get(f"/recordings/{sweep['id']}/frames.csv", params={"calibrated": 1})
    assert r.status_code == 409
    assert "decoded as inverted, this recording's as normal" in r.json()["detail"]
