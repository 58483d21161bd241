"""Writes the `mocap.inclination_deg` vectors: expected values from accmocap.mocap (Python).

Run from the repository root: `.venv/bin/python shared/vectors/generate_inclination.py`.
Deterministic (seeded), so re-running it changes nothing unless the maths changed.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
from accmocap.mocap.inclination import inclination_deg

KIND = "mocap.inclination_deg"
HERE = Path(__file__).resolve().parent
OUT = HERE / KIND
TOLERANCE = {"abs": 1e-9}  # degrees; both sides compute in float64


def _json_number(x: float) -> float | None:
    # JSON has no NaN: null stands for it (shared/vectors/README.md).
    return None if math.isnan(x) else float(x)


def write_vector(name: str, description: str, a: np.ndarray) -> None:
    expected = [_json_number(x) for x in inclination_deg(a)]
    vector = {
        "kind": KIND,
        "name": name,
        "description": description,
        "generator": "shared/vectors/generate_inclination.py",
        "input": {"a": [[float(v) for v in row] for row in a]},
        "expected": {"inclination_deg": expected},
        "tolerance": TOLERANCE,
    }
    text = json.dumps(vector, indent=2, allow_nan=False, ensure_ascii=False)
    # One row of numbers per line keeps the files short and diffable.
    text = re.sub(r"\[\s+([^\[\]{}]*?)\s+\]", lambda m: "[" + re.sub(r"\s+", " ", m[1]) + "]", text)
    OUT.mkdir(exist_ok=True)
    (OUT / f"{name}.json").write_text(text + "\n")


def main() -> None:
    rng = np.random.default_rng(20061)

    special = np.array(
        [
            [0.0, 0.0, -1.0],  # exactly ĝ: 0°
            [0.0, 0.0, 1.0],  # exactly −ĝ: 180°
            [0.0, 0.0, -9.81],  # ĝ in m/s², length does not matter
            [0.0, 0.0, 0.5],  # −ĝ, short
            [1.0, 0.0, 0.0],  # horizontal: 90°
            [0.0, -1.0, 0.0],
            [0.6, 0.8, 0.0],
            [-0.6, -0.8, -0.0],  # horizontal with a negative zero z
            [1.0, 0.0, -1.0],  # 45° from ĝ
            [1.0, 0.0, 1.0],  # 135°
            [0.0, -1.0, -math.sqrt(3.0)],  # 30°
            [1e-9, 0.0, -1.0],  # almost ĝ
            [1e-9, 0.0, 1.0],  # almost −ĝ
            [1e-200, 1e-200, -1e-200],  # tiny but not zero: 54.7356...°, no underflow
            [0.0, 0.0, 0.0],  # no direction: NaN (null)
        ]
    )
    write_vector(
        "special",
        "Exactly ĝ (0°), exactly −ĝ (180°), horizontal (90°), 30/45/135°, near the poles, "
        "a tiny vector, and the zero vector (NaN, null in JSON).",
        special,
    )

    unit = rng.normal(size=(64, 3))
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    write_vector("random_unit", "64 random unit vectors, uniform on the sphere (seeded).", unit)

    lengths = 10.0 ** rng.uniform(-2.0, 1.0, size=(64, 1))  # 0.01 .. 10 (g or full scale)
    direction = rng.normal(size=(64, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    write_vector(
        "random_nonunit",
        "64 random vectors of length 0.01 to 10: inclination does not depend on the length.",
        direction * lengths,
    )


if __name__ == "__main__":
    main()
