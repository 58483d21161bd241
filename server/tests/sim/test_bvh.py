"""BVH-driven sensors: forward kinematics, Y-up to z-up, scale, specific force."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from accmocap.errors import UserError
from accmocap.signal import SIGNAL
from accmocap.sim import simulate
from accmocap.sim.rotations import G_MPS2

N = SIGNAL.sensors
MOTIONS = Path(__file__).resolve().parents[3] / "fixtures" / "motions"

# A tiny skeleton: spine and head point up (BVH +y), the right leg hangs down, 120 Hz.
_HIERARCHY = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Head
    {
      OFFSET 0 10 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 5 0
      }
    }
  }
  JOINT RightUpLeg
  {
    OFFSET -3 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT RightLeg
    {
      OFFSET 0 -20 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 -20 0
      }
    }
  }
}
MOTION
"""


def _write_bvh(path: Path, frames: np.ndarray) -> Path:
    rows = "\n".join(" ".join(f"{v:.6f}" for v in row) for row in frames)
    path.write_text(_HIERARCHY + f"Frames: {len(frames)}\nFrame Time: 0.0083333333\n{rows}\n")
    return path


def _frames(n: int) -> np.ndarray:
    # channels: Hips 6, Spine 3, Head 3, RightUpLeg 3, RightLeg 3
    f = np.zeros((n, 18))
    f[:, 12] = 90.0  # RightUpLeg Zrotation 90 deg: the leg sticks out sideways (horizontal)
    return f


BONES = "Spine,Head,RightUpLeg,RightLeg,Spine"


def test_sensors_at_rest_read_gravity_in_the_right_direction(tmp_path):
    path = _write_bvh(tmp_path / "pose.bvh", _frames(240))
    sim = simulate(f"bvh:{path}", "ideal", 3.0, seed=1, overrides={"bones": BONES})
    t, v = sim.truth()
    a = v.reshape(len(t), N, 3)
    assert np.abs(np.linalg.norm(a, axis=-1) - 1).max() < 1e-6
    R = np.asarray(sim.motion.info["R_limb_from_sensor"])
    g_limb = np.einsum("sij,nsj->nsi", R, a)
    # limb x runs along the bone: spine and head point up (z-up after conversion), so gravity
    # is along limb -x; the rotated leg is horizontal, so gravity is across it
    np.testing.assert_allclose(g_limb[:, [0, 1, 4], 0], -1.0, atol=1e-6)
    np.testing.assert_allclose(g_limb[:, [2, 3], 0], 0.0, atol=1e-6)
    # 1.7 m standing height: the rest pose spans y = -40 .. 25 file units
    assert sim.motion.info["scale_m_per_unit"] == pytest.approx(1.7 / 65.0)


def test_a_rising_body_feels_its_acceleration_with_the_design_sign(tmp_path):
    accel_up_g = 0.2
    scale = 0.01  # metres per file unit, set explicitly
    n = 480  # 4 s at 120 Hz
    t = np.arange(n) / 120.0
    f = _frames(n)
    f[:, 1] = 0.5 * accel_up_g * G_MPS2 * t**2 / scale  # Hips Yposition: BVH y is up
    path = _write_bvh(tmp_path / "lift.bvh", f)
    sim = simulate(
        f"bvh:{path}", "ideal", 5.0, seed=1, overrides={"bones": BONES, "bvh_scale": scale}
    )
    tt, v = sim.truth()
    a = v.reshape(len(tt), N, 3)
    # away from the ease-in/out, f_global = g_hat - p''/g = (0, 0, -1.2): |a| = 1.2
    mid = (tt > 1.5) & (tt < 3.0)
    np.testing.assert_allclose(np.linalg.norm(a[mid], axis=-1), 1 + accel_up_g, atol=0.01)
    # and it points the way gravity does (limb -x for the upright spine)
    R = np.asarray(sim.motion.info["R_limb_from_sensor"])
    g_limb = np.einsum("ij,nj->ni", R[0], a[mid, 0])
    np.testing.assert_allclose(g_limb[:, 0], -(1 + accel_up_g), atol=0.01)


def test_real_walk_slowed_down_reads_about_one_g_and_holds_after_the_end():
    sim = simulate(
        f"bvh:{MOTIONS / 'cmu-07_01-walk.bvh'}", "ideal", 14.0, seed=2, overrides={"speed": 0.25}
    )
    info = sim.motion.info
    assert info["bones"] == ["Spine", "RightArm", "RightForeArm", "LeftArm", "LeftForeArm"]
    assert info["scale_m_per_unit"] > 0.03  # cgspeed units are not metres
    t, v = sim.truth()
    norm = np.linalg.norm(v.reshape(len(t), N, 3), axis=-1)
    moving = t < info["plays_s"]
    assert np.abs(np.median(norm[moving], axis=0) - 1).max() < 0.02
    assert norm[moving].max() < 2.5  # slowed 4x: no spikes
    # z-up after conversion: the spine points up (gravity along limb -x), the arms hang
    R = np.asarray(info["R_limb_from_sensor"])
    g_limb_x = np.einsum("sij,nsj->nsi", R, v.reshape(len(t), N, 3))[..., 0]
    assert np.median(g_limb_x[:, 0]) < -0.95
    assert np.median(g_limb_x[:, [1, 3]], axis=0).min() > 0.85
    held = t > info["plays_s"] + 0.01
    assert held.any() and np.abs(norm[held] - 1).max() < 1e-6
    assert sim.motion.segments[-1]["kind"] == "still"


def test_pirouette_at_real_speed_exceeds_the_sensor_range():
    sim = simulate(f"bvh:{MOTIONS / 'pirouette.bvh'}", "ideal", 6.0, seed=2)
    assert sim.motion.info["bones"] == ["chest", "rshldr", "rforearm", "lshldr", "lforearm"]
    t, v = sim.truth()
    norm = np.linalg.norm(v.reshape(len(t), N, 3), axis=-1)
    assert norm.max() > 4.0  # DESIGN.md section 4: real motion is fast


def test_bad_bones_and_files_are_user_errors(tmp_path):
    path = _write_bvh(tmp_path / "pose.bvh", _frames(20))
    with pytest.raises(UserError, match="its bones are: Hips, Spine"):
        simulate(f"bvh:{path}", "ideal", 1.0, overrides={"bones": "Spine,Head,Nope,RightLeg,Spine"})
    with pytest.raises(UserError, match="cannot guess"):
        simulate(f"bvh:{path}", "ideal", 1.0)
    with pytest.raises(UserError, match="cannot read BVH"):
        simulate(f"bvh:{tmp_path / 'missing.bvh'}", "ideal", 1.0)
