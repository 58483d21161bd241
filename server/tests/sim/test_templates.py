"""The simulator speaks the wizard's templates (issue 12, item 4): a calibration take performs
the wizard's own poses per bone, so the wizard's maths recovers every sensor's mounting, and a
calibration made against the wrong pose is refused on the take it would animate."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from accmocap.errors import UserError
from accmocap.mocap import limb_reading, mounting_calibration
from accmocap.mocap.mounting import hanging_fraction, hanging_problem
from accmocap.sim.motions import CalibrationMotion
from accmocap.sim.templates import (
    TEMPLATES,
    TemplateCalibrationMotion,
    TemplateWave,
    make_template_motion,
    templates_json,
)

ROOT = Path(__file__).resolve().parents[3]
WALK = ROOT / "fixtures" / "motions" / "cmu-07_01-walk.bvh"


def _rotation_error_deg(R: np.ndarray, R_true: np.ndarray) -> float:
    c = (np.trace(R @ R_true.T) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(c, -1, 1))))


def _held(motion, pose: str) -> np.ndarray:
    """The readings (n, 5, 3) of the first hold of a pose, as the wizard's detector takes it."""
    seg = next(s for s in motion.segments if s.get("pose") == pose)
    t = np.linspace(seg["t0_s"] + 0.3, seg["t1_s"] - 0.3, 30)
    return motion.specific_force_g(t)


@pytest.mark.parametrize("name", list(TEMPLATES))
def test_calibration_performs_the_wizards_poses_for_every_bone(name: str) -> None:
    motion = TemplateCalibrationMotion(name, 30.0, seed=3)
    # the wizard takes the first still pose as pose V, the next one as pose H
    firsts = [s["pose"] for s in motion.segments if s["kind"] == "still"][:2]
    assert firsts == ["V", "H"]
    v, h = _held(motion, "V"), _held(motion, "H")
    R_true = np.asarray(motion.info["R_limb_from_sensor"])
    for k, bone in enumerate(TEMPLATES[name].bones):
        cal = mounting_calibration(h[:, k], v[:, k], (0, 0, -1), bone.expect_b)
        assert cal.problems == []
        assert (
            _rotation_error_deg(cal.R_limb_from_sensor, R_true[k]) < 1e-3
        )  # degrees (arccos near 1)


def test_an_upright_bone_stands_in_pose_v() -> None:
    motion = TemplateCalibrationMotion("upper_body", 20.0, seed=1)
    R_true = np.asarray(motion.info["R_limb_from_sensor"])
    torso_v = _held(motion, "V")[:, 0]
    g_limb = limb_reading(R_true[0], torso_v)
    assert np.allclose(g_limb, [-1.0, 0.0, 0.0], atol=1e-9)  # gravity down the spine: upright


def test_the_issues_calibration_is_refused_on_the_wave_it_would_animate() -> None:
    """The old simulator hangs the torso for the wizard's "Stand upright": green, upside down."""
    old = CalibrationMotion(20.0, seed=5)
    v, h = _held(old, "V"), _held(old, "H")
    upright = TEMPLATES["upper_body"].bones[0].expect_b
    flipped = mounting_calibration(h[:, 0], v[:, 0], (0, 0, -1), upright)
    assert flipped.problems == []  # two poses cannot tell
    wave = TemplateWave("upper_body", 16.0, seed=5)  # same seed: the same mounting
    torso = wave.specific_force_g(np.arange(0.0, 16.0, 1 / 60))[:, 0]
    f = hanging_fraction(flipped.R_limb_from_sensor, torso)
    assert f > 0.95
    assert hanging_problem("torso", upright, f) == (
        "the torso reads as hanging in 100 % of the take: stand upright for this pose and "
        "calibrate it again"
    )
    # calibrated from the template's own take, the torso stands
    new = TemplateCalibrationMotion("upper_body", 20.0, seed=5)
    good = mounting_calibration(_held(new, "H")[:, 0], _held(new, "V")[:, 0], (0, 0, -1), upright)
    assert hanging_fraction(good.R_limb_from_sensor, torso) == 0.0


def test_wave_moves_the_templates_bones() -> None:
    wave = TemplateWave("upper_body", 8.0, seed=0)
    assert wave.info["bones"] == [b.name for b in TEMPLATES["upper_body"].bones]
    R, _ = wave.limb_pose(np.array([4.0]))
    # mid-wave: the right upper arm near horizontal, the left forearm hanging, bent a little
    assert abs(R[0, 1, 2, 0]) < 0.2
    assert R[0, 4, 2, 0] < -0.9
    one = TemplateWave("one_arm", 8.0, seed=0)
    assert one.info["bones"][:3] == ["right_upper_arm", "right_forearm", "right_hand"]
    with pytest.raises(UserError, match="upper_body or one_arm"):
        TemplateWave("legs", 8.0, seed=0)


def test_a_walk_for_the_legs_puts_the_sensors_on_the_legs() -> None:
    walk = make_template_motion("bvh:" + str(WALK), "legs", 6.0, 0, {"speed": 0.25})
    assert walk.info["bones"] == ["LowerBack", "RightUpLeg", "RightLeg", "LeftUpLeg", "LeftLeg"]
    arms = make_template_motion("bvh:" + str(WALK), "upper_body", 6.0, 0, {"speed": 0.25})
    assert arms.info["bones"][1:3] == ["RightArm", "RightForeArm"]


def test_unknown_template_is_one_sentence() -> None:
    with pytest.raises(UserError, match="choose upper_body, one_arm, legs"):
        make_template_motion("calibration", "tail", 5.0, 0, {})


def test_shared_templates_json_is_current() -> None:
    """web/src/session/document.ts is tested against this file (document.test.ts)."""
    on_disk = json.loads((ROOT / "shared" / "templates.json").read_text())
    assert on_disk == templates_json()


def test_cli_simulates_a_template_and_refuses_a_wave_for_the_legs(tmp_path, capsys) -> None:
    from accmocap.cli import main

    out, truth = str(tmp_path / "cal.wav"), str(tmp_path / "cal.csv")
    args = ["simulate", "--motion", "calibration", "--template", "legs", "--duration", "6"]
    assert main([*args, "--set", "sample_rate=8000", "-o", out, "--truth", truth]) == 0
    assert "template legs" in capsys.readouterr().out
    sidecar = json.loads((tmp_path / "cal.json").read_text())
    assert sidecar["template"] == "legs"
    assert sidecar["motion_info"]["g_limb_pose_V"][0] == [-1.0, 0.0, 0.0]  # the pelvis stands
    wave = ["simulate", "--motion", "wave", "--template", "legs", "-o", out]
    assert main(wave) == 2
    assert "use --template upper_body or one_arm" in capsys.readouterr().err
