"""A synthetic take for the export tests: the demo session's document (five bones with their
mounting calibrations, fixtures/demo/demo.json) and frames in g that swing every bone through
large angles, on a drifting ~59.7 Hz clock, with twist keys on two joints."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[3]


def demo_document() -> dict:
    doc = json.loads((REPO / "fixtures" / "demo" / "demo.json").read_text())["document"]
    doc["twist_keys"] = [
        {"bone": "torso", "t_s": 1.0, "twist_rad": 0.0},
        {"bone": "torso", "t_s": 4.0, "twist_rad": 0.8},
        {"bone": "right_upper_arm", "t_s": 2.0, "twist_rad": -0.5},
        {"bone": "right_upper_arm", "t_s": 6.0, "twist_rad": 2.9},
        {"bone": "right_upper_arm", "t_s": 7.0, "twist_rad": -2.9},  # across +-180 degrees
    ]
    return doc


def synthetic_take(doc: dict, duration_s: float = 8.0, seed: int = 3):
    """(t_s (n,), values_g (n, 15)): each sensor reads gravity for a limb that sways smoothly."""
    rng = np.random.default_rng(seed)
    dt = 1 / 59.7
    n = int(duration_s / dt)
    # the 555's clock drifts by 1 % and jitters by 10 us
    steps = dt * (1 + 0.01 * np.sin(np.arange(n) / 300))
    t = 0.25 + np.concatenate([[0.0], np.cumsum(steps[:-1])]) + rng.normal(0, 1e-5, n)
    values = np.zeros((n, 15))
    values[:, 2::3] = -1.0
    positions = ("s1", "s2", "s3", "s4", "s5")
    for b, bone in enumerate(doc["rig"]["bones"]):
        name = bone["name"]
        pos = doc["sensor_assignment"][name]["position"]
        R = np.asarray(doc["mounting_calibrations"][name]["R_limb_from_sensor"]).reshape(3, 3)
        # gravity in the limb frame: the torso near upright (-x), the limbs hanging (+x) and
        # swinging up to ~100 degrees
        base = np.array([-1.0, 0.0, 0.0]) if name == "torso" else np.array([1.0, 0.0, 0.0])
        amp = 0.3 if name == "torso" else 1.8
        ph = 0.7 * b
        a = base[None] * np.cos(amp * np.sin(0.9 * t + ph))[:, None]
        side = np.stack([np.zeros(n), np.cos(0.4 * t + ph), np.sin(0.4 * t + ph)], axis=1)
        a = a + side * np.sin(amp * np.sin(0.9 * t + ph))[:, None]
        a_sensor = a @ R  # R^T a per row
        k = positions.index(pos)
        values[:, 3 * k : 3 * k + 3] = a_sensor
    return t, values
