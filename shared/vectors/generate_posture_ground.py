"""Writes the mocap.hanging_problem and mocap.ground_lift vectors and shared/templates.json.

- mocap.hanging_problem: accmocap.mocap.mounting.hanging_fraction and hanging_problem (a
  calibration against its prompt, issue 12 item 4);
- mocap.ground_lift: accmocap.mocap.ground.ground_lift_m (ground contact, issue 12 item 6);
- shared/templates.json: the wizard's skeleton templates as accmocap.sim.templates holds them
  (web/src/session/document.ts's TEMPLATES are tested against it).

Run from the repository root: `.venv/bin/python shared/vectors/generate_posture_ground.py`.
Deterministic (seeded).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from accmocap.mocap import chain_positions, global_from_limb, limb_from_sensor
from accmocap.mocap.ground import ground_lift_m
from accmocap.mocap.mounting import hanging_fraction, hanging_problem
from accmocap.sim.templates import POSE_H, POSE_V, POSE_V_UP, TEMPLATES, templates_json

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from generate_mocap import random_rotation, write

GENERATOR = "shared/vectors/generate_posture_ground.py"


def hanging(rng: np.random.Generator) -> None:
    R_true = random_rotation(rng)  # R_limb_from_sensor of the torso's sensor
    # a take: the torso stands, swaying +-15 degrees; gravity in the limb frame near (-1, 0, 0)
    n = 40
    tilt = np.radians(15.0) * rng.uniform(-1, 1, size=(n, 2))
    g_limb = np.column_stack([-np.cos(tilt[:, 0]), np.sin(tilt[:, 0]), np.sin(tilt[:, 1])])
    g_limb /= np.linalg.norm(g_limb, axis=1, keepdims=True)
    a = g_limb @ R_true  # sensor reading: R_true^T g_limb
    # calibrations: right (the torso stood for pose V) and wrong (it hung like an arm)
    right = limb_from_sensor(
        R_true.T @ np.array(POSE_H), R_true.T @ np.array(POSE_V_UP), POSE_H, POSE_V_UP
    )
    wrong = limb_from_sensor(
        R_true.T @ np.array(POSE_H), R_true.T @ np.array(POSE_V), POSE_H, POSE_V_UP
    )
    cases = [
        ("torso", right, POSE_V_UP),
        ("torso", wrong, POSE_V_UP),
        ("right_upper_arm", wrong, POSE_V),
    ]
    fractions = [hanging_fraction(R, a) for _, R, _ in cases]
    write(
        "mocap.hanging_problem",
        "torso_upside_down",
        "A standing torso's 40 frames under three calibrations: made with the torso upright for "
        "pose V (kept), made with it hanging like an arm (refused: reads as hanging), and the "
        "same calibration for a bone whose pose V hangs (an arm: never refused).",
        {
            "bone": [c[0] for c in cases],
            "R_limb_from_sensor": [c[1].reshape(9) for c in cases],
            "expect_b": [c[2] for c in cases],
            "a": a,
        },
        {
            "hanging_fraction": fractions,
            "problem": [
                hanging_problem(c[0], c[2], f) for c, f in zip(cases, fractions, strict=True)
            ],
        },
        GENERATOR,
    )


def ground(rng: np.random.Generator) -> None:
    t = TEMPLATES["legs"]
    names = [b.name for b in t.bones]
    parents = [names.index(b.parent) if b.parent else -1 for b in t.bones]
    n = 6
    a_limb = rng.normal(size=(n, len(names), 3)) * 0.3 + np.array([1.0, 0.0, 0.0])
    a_limb[:, 0] = [-1.0, 0.0, 0.0]  # the pelvis upright
    R = global_from_limb(a_limb.reshape(-1, 3)).reshape(n, len(names), 3, 3)
    start, end = chain_positions(
        R, parents, [b.length_m for b in t.bones], [b.offset_m for b in t.bones], t.root_m
    )
    write(
        "mocap.ground_lift",
        "legs",
        "Six frames of the legs template, thighs and shins swinging: how far the body is raised "
        "so its lowest joint (a foot) touches z = 0.",
        {"start": start.reshape(n, -1), "end": end.reshape(n, -1), "bones": len(names)},
        {"lift_m": ground_lift_m(start, end)},
        GENERATOR,
    )


def main() -> None:
    rng = np.random.default_rng(1212)
    hanging(rng)
    ground(rng)
    out = HERE.parent / "templates.json"
    out.write_text(json.dumps(templates_json(), indent=1) + "\n")


if __name__ == "__main__":
    main()
