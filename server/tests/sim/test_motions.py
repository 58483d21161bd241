"""The truth: what the sensors feel for each scripted motion (DESIGN.md section 2 convention)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from accmocap.signal import SIGNAL
from accmocap.sim import simulate
from accmocap.sim.motions import CalibrationMotion, SweepMotion

N = SIGNAL.sensors


def _truth(motion, duration_s, seed=0):
    sim = simulate(motion, "ideal", duration_s=duration_s, seed=seed)
    t, v = sim.truth()
    return sim, t, v.reshape(len(t), N, 3)


def test_static_truth_is_unit_gravity_everywhere_and_segments_alternate():
    sim, t, a = _truth("static", 30.0, seed=7)
    assert np.abs(np.linalg.norm(a, axis=-1) - 1).max() < 1e-9
    assert t[1] - t[0] == pytest.approx(1 / 480)
    segs = sim.motion.segments
    kinds = [s["kind"] for s in segs]
    assert kinds[0] == "still" and set(kinds) == {"still", "moving"}
    assert all(a != b for a, b in itertools.pairwise(kinds))
    holds = [s["t1_s"] - s["t0_s"] for s in segs[1:-1] if s["kind"] == "still"]
    assert min(holds) >= 1.0 and max(holds) <= 3.0
    # held means held: the truth does not move inside a still segment
    for s in segs:
        if s["kind"] == "still":
            inside = (t >= s["t0_s"]) & (t <= s["t1_s"])
            assert np.ptp(a[inside], axis=0).max() < 1e-12
    # poses are random: the held directions spread over the sphere
    mids = [np.searchsorted(t, 0.5 * (s["t0_s"] + s["t1_s"])) for s in segs if s["kind"] == "still"]
    assert np.abs(a[mids].reshape(-1, 3).mean(axis=0)).max() < 0.3


def test_sweep_covers_the_sphere_with_short_knocks():
    sim, t, a = _truth("sweep", 60.0, seed=3)
    norm = np.linalg.norm(a, axis=-1)
    knocks = [s for s in sim.motion.segments if s["kind"] == "knock"]
    assert len(knocks) >= 3
    in_knock = np.zeros(len(t), dtype=bool)
    for k in knocks:
        assert k["t1_s"] - k["t0_s"] == pytest.approx(SweepMotion.KNOCK_S)
        inside = (t >= k["t0_s"]) & (t < k["t1_s"])
        in_knock |= inside
        assert norm[inside, k["sensor"]].max() > 1.5 or k["peak_g"] < 1.6
    assert np.abs(norm[~in_knock] - 1).max() < 1e-9
    rng = np.random.default_rng(0)
    probes = rng.standard_normal((300, 3))
    probes /= np.linalg.norm(probes, axis=1, keepdims=True)
    for s in range(N):
        d = a[~in_knock, s]
        worst = np.degrees(np.arccos(np.clip((probes @ d.T).max(axis=1), -1, 1))).max()
        assert worst < 20.0  # no direction farther than 20 deg from the sensor's path
    assert any(s["kind"] == "still" for s in sim.motion.segments)


def test_calibration_poses_read_gravity_through_the_mounting_rotation():
    sim, t, a = _truth("calibration", 40.0, seed=5)
    R = np.asarray(sim.motion.info["R_limb_from_sensor"])
    segs = [s for s in sim.motion.segments if s["kind"] == "still"]
    assert {s["pose"] for s in segs} >= {"H", "V"}
    for pose, g_limb in (("H", CalibrationMotion.G_LIMB_H), ("V", CalibrationMotion.G_LIMB_V)):
        s = next(x for x in segs if x["pose"] == pose and x["t1_s"] - x["t0_s"] >= 3.9)
        i = np.searchsorted(t, 0.5 * (s["t0_s"] + s["t1_s"]))
        np.testing.assert_allclose(
            np.einsum("sij,sj->si", R, a[i]), np.tile(g_limb, (N, 1)), atol=1e-9
        )
    # DESIGN.md section 2: R_limb<-sensor = [b, -a x b, -a]^T recovers the mounting exactly
    iH = np.searchsorted(t, next(0.5 * (x["t0_s"] + x["t1_s"]) for x in segs if x["pose"] == "H"))
    iV = np.searchsorted(
        t, next(0.5 * (x["t0_s"] + x["t1_s"]) for x in segs[1:] if x["pose"] == "V")
    )
    for s in range(N):
        aH, bV = a[iH, s], a[iV, s]
        est = np.array([bV, -np.cross(aH, bV), -aH])
        np.testing.assert_allclose(est, R[s], atol=1e-9)


def test_wave_has_real_kinematics():
    sim, t, a = _truth("wave", 8.0, seed=2)
    norm = np.linalg.norm(a, axis=-1)
    bones = sim.motion.info["bones"]
    assert bones[0] == "torso" and bones[3] == "right_hand"
    assert np.abs(norm[:, 0] - 1).max() < 0.02  # the torso only sways
    waving = (t > 3.0) & (t < 6.0)
    assert norm[waving, 3].max() > 1.3  # the hand's linear acceleration is large
    assert norm[waving, 3].min() < 0.8
    # at rest the arm hangs: every right-arm bone points down (gravity along limb +x), tilted
    # only by the torso's sway (4 deg and 2 deg peaks)
    R = np.asarray(sim.motion.info["R_limb_from_sensor"])
    i = np.searchsorted(t, 0.75)
    g_limb = np.einsum("sij,sj->si", R, a[i])
    tilt_deg = np.degrees(
        np.arccos(np.clip(g_limb[1:4, 0] / np.linalg.norm(g_limb[1:4], axis=1), -1, 1))
    )
    assert tilt_deg.max() < 6.0  # sway tilt plus its small linear acceleration
    # the truth's p'' is continuous (no finite-difference spikes): small steps between rows
    assert np.abs(np.diff(a, axis=0)).max() < 0.1


def test_unknown_motion_names_the_valid_ones():
    from accmocap.errors import UserError

    with pytest.raises(UserError, match="static, still, sweep, calibration, wave or bvh"):
        simulate("jump", "ideal", 1.0)
