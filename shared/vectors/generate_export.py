"""Writes the mocap.clip_bone_rotation vectors: a clip joint's world rotation from rest W (x, y,
z, w) and its bone's rest direction -> the session bone's R_global_from_limb =
W . rest_limb_frame(dir) (accmocap.export.skeleton, accmocap.clips.mapping; the TypeScript twin
is web/src/mocap/clipPose.ts). Directions up, down, sideways, forward and oblique cover every
branch of rest_limb_frame. Run from the repository root:
`.venv/bin/python shared/vectors/generate_export.py`. Deterministic (seeded).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from accmocap.export.skeleton import rest_limb_frame

HERE = Path(__file__).resolve().parent


def main() -> None:
    rng = np.random.default_rng(13)
    dirs = [
        [0, 0, 1],
        [0, 0, -1],
        [0, -1, 0],
        [0, 1, 0],
        [1, 0, 0],
        [0.3, -0.2, 0.9],
        [-0.5, 0.4, -0.77],
        [0.6, 0.6, 0.2],
    ]
    dirs += rng.normal(size=(8, 3)).tolist()
    W = Rotation.random(len(dirs), random_state=13).as_quat()
    R = [
        (Rotation.from_quat(q).as_matrix() @ rest_limb_frame(np.array(d))).reshape(-1)
        for q, d in zip(W, dirs, strict=True)
    ]
    vector = {
        "kind": "mocap.clip_bone_rotation",
        "name": "mixed",
        "description": "Clip joints with random world rotations from rest and rest directions "
        "up, down, sideways, forward, oblique and random: the session bones' R_global_from_limb.",
        "generator": "shared/vectors/generate_export.py",
        "input": {
            "rest_dir": [[float(x) for x in d] for d in dirs],
            "quat_xyzw": [[float(x) for x in q] for q in W],
        },
        "expected": {"R": [[float(x) for x in r] for r in R]},
        "tolerance": {"abs": 1e-6},  # the TypeScript side goes through float32 quaternions
    }
    out = HERE / "mocap.clip_bone_rotation"
    out.mkdir(exist_ok=True)
    (out / "mixed.json").write_text(json.dumps(vector, indent=2) + "\n")


if __name__ == "__main__":
    main()
