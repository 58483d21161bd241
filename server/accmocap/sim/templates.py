"""The simulator speaks the wizard's skeleton templates (issue 12, item 4).

The calibration wizard (web/src/ui/CalibratePage.tsx) offers three templates (web/src/session/
document.ts: TEMPLATES) and asks, per bone, for two held poses: pose V first (the rest pose:
"Stand upright and still" for a torso or pelvis, whose bone then points up, gravity (-1, 0, 0)
in the limb frame; "Let the arm hang" / "legs hanging" for a limb, gravity (1, 0, 0)), then
pose H (gravity (0, 0, -1): limb z up). ``TEMPLATES`` is the Python copy of those rigs (held to
the web's by shared/templates.json, written by ``python -m accmocap.sim.templates``), with
the sensor position each bone gets: s1 on the first bone, s2 on the second, ...

- ``TemplateCalibrationMotion``: ``--motion calibration --template T`` performs the wizard's
  prompts for T: every bone with a sensor holds its own pose V, then its pose H, then V again
  and two relaxed poses, so the wizard's first and second still poses are V and H for every
  chain. Sensors the template leaves unused lie still on a table.
- ``TemplateWave``: the arm wave with the bones of ``upper_body`` (torso and both arms, the left
  forearm added) or ``one_arm`` (the right arm and hand).
- ``bvh_bones``: the BVH bones that carry the sensors for a template (the legs: the walk).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from accmocap.errors import UserError
from accmocap.sim import randomness
from accmocap.sim.motions import N_SENSORS, Motion, PoseSchedule, WaveMotion, _hold_times
from accmocap.sim.rotations import random_rotations, rot_y, slerp_unit

Vec3 = tuple[float, float, float]
POSE_H: Vec3 = (0.0, 0.0, -1.0)  # limb z up
POSE_V: Vec3 = (1.0, 0.0, 0.0)  # bone pointing down
POSE_V_UP: Vec3 = (-1.0, 0.0, 0.0)  # a torso or pelvis standing upright: bone pointing up


@dataclass(frozen=True)
class TemplateBone:
    name: str
    parent: str | None
    length_m: float
    offset_m: Vec3 = (0.0, 0.0, 0.0)  # in the parent's limb frame (a root: global)
    expect_b: Vec3 = POSE_V  # gravity in the limb frame in pose V; pose H is always POSE_H

    def to_rig_bone(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "parent": self.parent,
            "length_m": self.length_m,
            "offset_m": list(self.offset_m),
            "expect_a": list(POSE_H),
            "expect_b": list(self.expect_b),
        }


@dataclass(frozen=True)
class Template:
    name: str
    root_m: Vec3
    bones: tuple[TemplateBone, ...]  # bone k carries sensor s(k+1)

    def rig(self) -> dict[str, Any]:
        """The session document's rig (accmocap.session.document.Rig) for this template."""
        return {
            "template": self.name,
            "root_m": list(self.root_m),
            "bones": [b.to_rig_bone() for b in self.bones],
        }

    def sensor_assignment(self) -> dict[str, dict[str, str]]:
        return {b.name: {"position": f"s{k + 1}"} for k, b in enumerate(self.bones)}


TEMPLATES: dict[str, Template] = {
    "upper_body": Template(
        "upper_body",
        (0.0, 0.0, 1.0),
        (
            TemplateBone("torso", None, 0.5, expect_b=POSE_V_UP),
            TemplateBone("right_upper_arm", "torso", 0.3, (0.0, -0.18, 0.0)),
            TemplateBone("right_forearm", "right_upper_arm", 0.27),
            TemplateBone("left_upper_arm", "torso", 0.3, (0.0, 0.18, 0.0)),
            TemplateBone("left_forearm", "left_upper_arm", 0.27),
        ),
    ),
    "one_arm": Template(
        "one_arm",
        (0.0, -0.18, 1.5),
        (
            TemplateBone("upper_arm", None, 0.3),
            TemplateBone("forearm", "upper_arm", 0.27),
            TemplateBone("hand", "forearm", 0.09),
        ),
    ),
    "legs": Template(
        "legs",
        (0.0, 0.0, 1.0),
        (
            TemplateBone("pelvis", None, 0.1, expect_b=POSE_V_UP),
            TemplateBone("right_thigh", "pelvis", 0.45, (-0.1, -0.1, 0.0)),
            TemplateBone("right_shin", "right_thigh", 0.43),
            TemplateBone("left_thigh", "pelvis", 0.45, (-0.1, 0.1, 0.0)),
            TemplateBone("left_shin", "left_thigh", 0.43),
        ),
    ),
}


def template(name: str) -> Template:
    if name not in TEMPLATES:
        raise UserError(f"unknown template {name!r}; choose {', '.join(TEMPLATES)}")
    return TEMPLATES[name]


# -- the calibration take -----------------------------------------------------------------


class TemplateCalibrationMotion(Motion):
    """The wizard's mounting-calibration prompts for one template, every chain at once.

    One round: pose V (4 s, the rest pose, first), pose H (4 s), pose V (4 s), two relaxed
    poses (2 s each, within 25 degrees of pose V); then again. Each sensor is mounted with a
    fixed random rotation (``R_limb_from_sensor``, in the sidecar, the same draw as
    ``calibration`` and ``wave`` with the same seed); limbs turn about their own sensor, so
    there is no linear acceleration, and |a| = 1 throughout.
    """

    name = "calibration"
    RELAXED_DEG = 25.0

    def __init__(self, template_name: str, duration_s: float, seed: int):
        super().__init__()
        t = template(template_name)
        rng = randomness.generator(seed, randomness.STREAM_MOTION)
        R_limb_from_sensor = random_rotations(rng, N_SENSORS)
        round_holds = [4.0, 4.0, 4.0, 2.0, 2.0]
        round_kinds = ["V", "H", "V", "relaxed", "relaxed"]
        starts, ends = _hold_times(rng, duration_s, round_holds, (0.8, 1.2))
        n_bones = len(t.bones)
        v = np.array([POSE_V] * N_SENSORS)
        v[:n_bones] = [b.expect_b for b in t.bones]
        table = np.array(POSE_H)  # an unused sensor lies on the table
        g_limb = np.empty((len(starts), N_SENSORS, 3))
        labels = []
        for k in range(len(starts)):
            kind = round_kinds[k % len(round_kinds)]
            labels.append({"pose": kind})
            if kind == "H":
                g_limb[k] = POSE_H
            elif kind == "V":
                g_limb[k] = v
            else:  # tilt pose V a little towards a random direction
                away = rng.normal(size=(N_SENSORS, 3))
                away -= np.sum(away * v, axis=1, keepdims=True) * v
                away /= np.linalg.norm(away, axis=1, keepdims=True)
                s = np.full(N_SENSORS, self.RELAXED_DEG / 90.0 * rng.uniform(0.4, 1.0))
                g_limb[k] = slerp_unit(v, away, s)
            g_limb[k, n_bones:] = table
        poses = np.einsum("sji,ksj->ksi", R_limb_from_sensor, g_limb)
        self.schedule = PoseSchedule(starts, ends, poses)
        self.segments = self.schedule.segments(duration_s, labels)
        self.info = {
            "template": t.name,
            "bones": [b.name for b in t.bones],
            "R_limb_from_sensor": np.round(R_limb_from_sensor, 12).tolist(),
            "g_limb_pose_H": list(POSE_H),
            "g_limb_pose_V": v[:n_bones].tolist(),
        }

    def specific_force_g(self, t_s: np.ndarray) -> np.ndarray:
        return self.schedule.evaluate(t_s)


# -- the wave -----------------------------------------------------------------------------


class TemplateWave(WaveMotion):
    """WaveMotion with the sensors on a template's bones (the right arm waves).

    ``upper_body``: torso, right upper arm, right forearm, left upper arm, left forearm (the
    left elbow bent 10-15 degrees as the arm swings). ``one_arm``: the right upper arm, forearm
    and hand; sensors s4 and s5 ride on the torso and the left upper arm, unassigned.
    """

    LEFT_FOREARM_M = 0.27
    ORDER: ClassVar[dict[str, tuple[str, ...]]] = {
        "upper_body": (
            "torso",
            "right_upper_arm",
            "right_forearm",
            "left_upper_arm",
            "left_forearm",
        ),
        "one_arm": ("right_upper_arm", "right_forearm", "right_hand", "torso", "left_upper_arm"),
    }

    def __init__(self, template_name: str, duration_s: float, seed: int):
        template(template_name)
        if template_name not in self.ORDER:
            raise UserError(
                f"the wave moves the arms, not the {template_name.replace('_', ' ')}: use "
                "--template upper_body or one_arm (a walk fits the legs: bvh:...walk.bvh)"
            )
        super().__init__(duration_s, seed)
        self.template = template_name
        self.order = self.ORDER[template_name]
        lengths = dict(zip(WaveMotion.BONES, WaveMotion.LENGTH_M, strict=True))
        lengths["left_forearm"] = self.LEFT_FOREARM_M
        self.lengths = np.array([lengths[b] for b in self.order])
        self.info = {
            **self.info,
            "template": template_name,
            "bones": list(self.order),
            "bone_length_m": self.lengths.tolist(),
        }

    def limb_pose(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        R, joints = super().limb_pose(t_s)
        t = np.asarray(t_s, dtype=float)
        bend = np.radians(12.0) + np.radians(3.0) * np.sin(2 * np.pi * 0.5 * t + 0.4)
        R_lfore = R[:, 4] @ rot_y(-bend)
        l_elbow = joints[:, 4] + WaveMotion.LENGTH_M[4] * R[:, 4, :, 0]
        by_name = {b: (R[:, k], joints[:, k]) for k, b in enumerate(WaveMotion.BONES)}
        by_name["left_forearm"] = (R_lfore, l_elbow)
        R_out = np.stack([by_name[b][0] for b in self.order], axis=1)
        j_out = np.stack([by_name[b][1] for b in self.order], axis=1)
        return R_out, j_out

    def sensor_pose(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        R_global_from_limb, joints = self.limb_pose(t_s)
        half = 0.5 * self.lengths[None, :, None]
        p = joints + half * R_global_from_limb[..., :, 0]
        return R_global_from_limb @ self.R_limb_from_sensor[None], p


# -- BVH ----------------------------------------------------------------------------------

# Per template, the BVH bones (first name found, case-insensitive) for sensors s1..s5. The
# pelvis rides on the lower back (its bone points up, as the template's does); a template
# with fewer bones puts the spare sensors on bones of its own, unassigned.
BVH_BONES: dict[str, tuple[tuple[str, ...], ...]] = {
    "upper_body": (
        ("chest", "spine", "spine1", "spine2", "upperchest", "abdomen", "torso"),
        ("rshldr", "rightarm", "rightupperarm", "r_upperarm", "rupperarm", "rarm"),
        ("rforearm", "rightforearm", "r_forearm", "rlowerarm", "rightlowerarm"),
        ("lshldr", "leftarm", "leftupperarm", "l_upperarm", "lupperarm", "larm"),
        ("lforearm", "leftforearm", "l_forearm", "llowerarm", "leftlowerarm"),
    ),
    "one_arm": (
        ("rshldr", "rightarm", "rightupperarm", "r_upperarm", "rupperarm", "rarm"),
        ("rforearm", "rightforearm", "r_forearm", "rlowerarm", "rightlowerarm"),
        ("rhand", "righthand", "r_hand"),
        ("chest", "spine", "spine1", "spine2", "upperchest", "abdomen", "torso"),
        ("lshldr", "leftarm", "leftupperarm", "l_upperarm", "lupperarm", "larm"),
    ),
    "legs": (
        ("lowerback", "abdomen", "spine", "hips", "pelvis"),
        ("rthigh", "rightupleg", "rightthigh", "r_thigh", "rupleg"),
        ("rshin", "rightleg", "rightshin", "r_shin", "rleg", "rightlowerleg"),
        ("lthigh", "leftupleg", "leftthigh", "l_thigh", "lupleg"),
        ("lshin", "leftleg", "leftshin", "l_shin", "lleg", "leftlowerleg"),
    ),
}


def bvh_bone_candidates(template_name: str) -> tuple[tuple[str, ...], ...]:
    template(template_name)
    return BVH_BONES[template_name]


# -- the motions --------------------------------------------------------------------------


def make_template_motion(
    spec: str, template_name: str, duration_s: float, seed: int, params: dict[str, Any]
) -> Motion:
    """``calibration | wave | bvh:PATH`` for a template; other motions do not depend on one."""
    template(template_name)
    if spec == "calibration":
        return TemplateCalibrationMotion(template_name, duration_s, seed)
    if spec == "wave":
        return TemplateWave(template_name, duration_s, seed)
    if spec.startswith("bvh:"):
        from accmocap.sim.bvh import BvhMotion

        return BvhMotion(spec[4:], duration_s, seed, params, bvh_bone_candidates(template_name))
    from accmocap.sim.motions import make_motion

    return make_motion(spec, duration_s, seed, params)


def templates_json() -> dict[str, Any]:
    """shared/templates.json: every template's rig and sensor assignment."""
    return {
        name: {"rig": t.rig(), "sensor_assignment": t.sensor_assignment()}
        for name, t in TEMPLATES.items()
    }


if __name__ == "__main__":  # python -m accmocap.sim.templates > shared/templates.json
    print(json.dumps(templates_json(), indent=1))
