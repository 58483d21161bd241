"""Mounting calibration (DESIGN.md section 2, item 2): the TRIAD from poses H and V."""

import json

import numpy as np
import pytest
from accmocap.errors import UserError
from accmocap.mocap import limb_from_sensor, mounting_calibration
from tests.conftest import REPO


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_perpendicular_readings_give_the_designs_matrix():
    rng = np.random.default_rng(1)
    for _ in range(50):
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        b = np.cross(a, rng.normal(size=3))
        b /= np.linalg.norm(b)
        R = limb_from_sensor(a, b)
        np.testing.assert_allclose(R, np.array([b, -np.cross(a, b), -a]), atol=1e-12)
        np.testing.assert_allclose(R @ a, [0, 0, -1], atol=1e-12)
        np.testing.assert_allclose(R @ b, [1, 0, 0], atol=1e-12)


def test_recovers_a_random_mounting_and_is_a_rotation():
    rng = np.random.default_rng(2)
    for _ in range(50):
        R_true = random_rotation(rng)
        a = R_true.T @ [0, 0, -1] * 0.97  # the length does not matter
        b = R_true.T @ [1, 0, 0] * 1.04
        R = limb_from_sensor(a, b)
        np.testing.assert_allclose(R, R_true, atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)


def test_per_bone_expected_directions_torso_points_up():
    rng = np.random.default_rng(3)
    R_true = random_rotation(rng)
    up_bone = (-1.0, 0.0, 0.0)  # a torso in pose V: its bone points up
    a = R_true.T @ [0, 0, -1]
    b = R_true.T @ np.array(up_bone)
    np.testing.assert_allclose(limb_from_sensor(a, b, expect_b=up_bone), R_true, atol=1e-12)


def test_imperfect_readings_share_the_error_evenly():
    # b tilted 6 degrees towards a: each ends 3 degrees from where it should be
    a = np.array([0.0, 0.0, -1.0])
    t = np.radians(6.0)
    b = np.array([np.cos(t), 0.0, -np.sin(t)])
    R = limb_from_sensor(a, b)
    err_a = np.degrees(np.arccos(np.clip(R @ a @ [0, 0, -1], -1, 1)))
    err_b = np.degrees(np.arccos(np.clip(R @ b @ [1, 0, 0], -1, 1)))
    assert err_a == pytest.approx(3.0, abs=1e-9) and err_b == pytest.approx(3.0, abs=1e-9)


def test_quality_figures_and_a_bad_pose_is_named():
    rng = np.random.default_rng(4)
    still_h = np.array([0, 0, -1.0]) + rng.normal(scale=0.002, size=(60, 3))
    still_v = np.array([1.0, 0, 0]) + rng.normal(scale=0.002, size=(60, 3))
    good = mounting_calibration(still_h, still_v)
    assert good.angle_ab_deg == pytest.approx(90.0, abs=0.5)
    assert good.pose_a.std_g < 0.005 and good.problems == []
    shaky_v = np.array([1.0, 0, 0]) + rng.normal(scale=0.1, size=(60, 3))
    bad = mounting_calibration(still_h, shaky_v)
    assert any("second pose was not still" in p for p in bad.problems)
    tilted = np.array([np.cos(0.5), 0, -np.sin(0.5)]) + 0 * still_v
    assert any("degrees apart" in p for p in mounting_calibration(still_h, tilted).problems)
    json.dumps(good.to_dict(), allow_nan=False)


def test_the_same_pose_twice_is_refused_in_words():
    with pytest.raises(UserError, match="the two poses read the same"):
        limb_from_sensor([0, 0, -1], [0, 0, -2])
    with pytest.raises(UserError, match="no direction"):
        limb_from_sensor([0, 0, 0], [1, 0, 0])


def test_simulated_calibration_session_recovers_every_mounting():
    """The simulator's calibration motion (truth in g): poses H and V give R_limb_from_sensor."""
    folder = REPO / "fixtures" / "calibration_laptop_22k"
    side = json.loads((folder / "truth.json").read_text())
    truth = np.loadtxt(folder / "truth.csv", delimiter=",", skiprows=1)
    t, a = truth[:, 0], truth[:, 1:].reshape(-1, 5, 3)

    def pose(name):
        seg = next(s for s in side["segments"] if s.get("pose") == name and s["t0_s"] > 0.5)
        return a[(t > seg["t0_s"] + 0.2) & (t < seg["t1_s"] - 0.2)]

    H, V = pose("H"), pose("V")
    for s in range(5):
        cal = mounting_calibration(H[:, s], V[:, s])
        R_true = np.array(side["motion_info"]["R_limb_from_sensor"][s])
        np.testing.assert_allclose(cal.R_limb_from_sensor, R_true, atol=1e-5)
        assert cal.problems == []
