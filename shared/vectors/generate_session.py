"""Writes the session.* vectors: the session document between the two languages.

- session.read: a document Python wrote (the demo's, through accmocap.session.document, with
  twist keys, a clip, a retiming and a comment) and what the web reads from it: each bone's
  sensor and R_limb_from_sensor as the solver takes it, the mounting quality line the wizard
  shows ("still to 0.001 g", not 0.000), the twist per joint at given times, the take it plays.
- session.write: what the web writes: a document built by web/src/session/document.ts from
  pose samples (web/src/mocap/mounting.ts), twist edits, serials and takes; its expected value is
  the same document built by Python, and tests/python/test_session_vectors.py checks that the
  server's model reads it back unchanged.

Run from the repository root: `.venv/bin/python shared/vectors/generate_session.py`.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO / "tests" / "python"))

from accmocap.session.document import SessionDocument
from session_twin import build_document, read_document

sys.path.insert(0, str(HERE))
from generate_mocap import write as write_vector

GENERATOR = "shared/vectors/generate_session.py"


def write(kind: str, name: str, description: str, inp: dict, expected: dict) -> None:
    write_vector(kind, name, description, inp, expected, generator=GENERATOR)


def read_vectors() -> None:
    demo = json.loads((REPO / "fixtures" / "demo" / "demo.json").read_text())["document"]
    doc = SessionDocument.model_validate(
        {
            **demo,
            "takes": [
                {"recording_id": "rec-calibration", "role": "mounting_calibration"},
                {"recording_id": "rec-wave", "role": "motion"},
            ],
            "twist_keys": [
                {"bone": "torso", "t_s": 0.0, "twist_rad": 0.5},
                {"bone": "right_upper_arm", "t_s": 1.0, "twist_rad": 3.0},
                {"bone": "right_upper_arm", "t_s": 2.5, "twist_rad": -3.0},
                {"bone": "right_upper_arm", "t_s": 4.0, "twist_rad": -2.0},
            ],
            "clips": [
                {
                    "id": "clip-1",
                    "name": "wave.bvh",
                    "format": "bvh",
                    "fps": 120.0,
                    "frames": 960,
                    "duration_s": 8.0,
                    "joints": ["Hips", "RightArm"],
                    "bone_map": {"Hips": "torso", "RightArm": "right_upper_arm"},
                    "time_map": {
                        "take": "rec-wave",
                        "method": "linear",
                        "take_t": [0.0, 16.0, 32.0],
                        "source_t": [0.0, 4.0, 8.0],
                    },
                }
            ],
            "retiming": [
                {
                    "clip": "clip-1",
                    "take": "rec-wave",
                    "pairs": [{"take_t": 16.0, "source_t": 4.0, "pinned": True}],
                    "method": "linear",
                    "sensor_pairs": [{"bone": "right_upper_arm", "position": "s2"}],
                }
            ],
            "comments": [
                {
                    "id": "c1",
                    "t_s": 3.5,
                    "text": "the hand\nflips here",
                    "author": None,
                    "created_at": "2026-12-16T12:00:00Z",
                }
            ],
        }
    )
    stored = doc.model_dump(mode="json")
    t_s = [0.0, 1.0, 1.75, 2.5, 3.2, 9.0]
    write(
        "session.read",
        "demo",
        "The demo's session document as the server stores it (written by Python), read by each "
        "side: sensors, R_limb_from_sensor, the wizard's quality line, twist per joint, the take.",
        {"document": stored, "t_s": t_s},
        read_document(stored, t_s),
    )


def write_vectors() -> None:
    rng = np.random.default_rng(2010)
    rig = {
        "template": "upper_body",
        "root_m": [0.0, 0.0, 1.0],
        "bones": [
            {"name": "torso", "parent": None, "length_m": 0.5, "offset_m": [0.0, 0.0, 0.0],
             "expect_a": [0.0, 0.0, -1.0], "expect_b": [-1.0, 0.0, 0.0]},
            {"name": "right_upper_arm", "parent": "torso", "length_m": 0.3,
             "offset_m": [0.0, -0.18, 0.0], "expect_a": [0.0, 0.0, -1.0],
             "expect_b": [1.0, 0.0, 0.0]},
        ],
    }  # fmt: skip
    poses = []
    for bone in rig["bones"]:
        q, r = np.linalg.qr(rng.normal(size=(3, 3)))
        R = q * np.sign(np.diag(r))
        R = R if np.linalg.det(R) > 0 else -R
        sa = R.T @ np.asarray(bone["expect_a"]) + rng.normal(scale=0.003, size=(30, 3))
        sb = R.T @ np.asarray(bone["expect_b"]) + rng.normal(scale=0.004, size=(30, 3))
        poses.append({"bone": bone["name"], "samples_a": sa, "samples_b": sb})
    inp = {
        "name": "written by the web",
        "rig": rig,
        "assignment": {"torso": "s1", "right_upper_arm": "s3"},
        "serials": {"s1": "A-17", "s3": "B-4"},
        "poses": poses,
        "twist_keys": [
            {"bone": "torso", "t_s": 0.5, "twist_rad": 0.25},
            {"bone": "right_upper_arm", "t_s": 0.0, "twist_rad": -1.0},
            {"bone": "right_upper_arm", "t_s": 2.0, "twist_rad": 1.5},
        ],
        "takes": [
            {"recording_id": "rec-poses", "role": "mounting_calibration"},
            {"recording_id": "rec-sweep", "role": "range_sweep"},
            {"recording_id": "rec-dance", "role": "motion"},
        ],
        "active_take": "rec-dance",
    }
    write(
        "session.write",
        "calibrated_and_keyed",
        "A document the web builds (rig, sensors and serials, two mounting calibrations from pose "
        "samples, twist keys, takes with roles); the server's model must read it unchanged.",
        inp,
        {"document": build_document(inp)},
    )


def main() -> None:
    read_vectors()
    write_vectors()


if __name__ == "__main__":
    main()
