"""Writes the mocap.* vectors (other than inclination): expected values from accmocap.mocap.

Kinds: mocap.limb_from_sensor, mocap.mounting_calibration, mocap.global_from_limb,
mocap.twist_at, mocap.chain_positions, mocap.lowpass, mocap.reliability, mocap.range_apply.
Run from the repository root: `.venv/bin/python shared/vectors/generate_mocap.py`.
Deterministic (seeded), so re-running it changes nothing unless the maths changed.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
from accmocap.mocap import (
    accel_error_g,
    chain_positions,
    global_from_limb,
    limb_from_sensor,
    lowpass_causal,
    lowpass_zero_phase,
    mounting_calibration,
    reliability,
    twist_at,
)
from accmocap.mocap.mounting import angle_deg
from accmocap.mocap.range_cal import RangeCalibration

HERE = Path(__file__).resolve().parent
GENERATOR = "shared/vectors/generate_mocap.py"
TOLERANCE = {"abs": 1e-9}  # both sides compute in float64


def _plain(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, float | np.floating):
        return None if math.isnan(float(x)) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def write(
    kind: str, name: str, description: str, inp: dict, expected: dict, generator: str = GENERATOR
) -> None:
    vector = {
        "kind": kind,
        "name": name,
        "description": description,
        "generator": generator,
        "input": _plain(inp),
        "expected": _plain(expected),
        "tolerance": TOLERANCE,
    }
    text = json.dumps(vector, indent=2, allow_nan=False, ensure_ascii=False)
    text = re.sub(r"\[\s+([^\[\]{}]*?)\s+\]", lambda m: "[" + re.sub(r"\s+", " ", m[1]) + "]", text)
    out = HERE / kind
    out.mkdir(exist_ok=True)
    (out / f"{name}.json").write_text(text + "\n")


def unit_rows(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def mounting(rng: np.random.Generator) -> None:
    n = 24
    a, b, ea, eb = [], [], [], []
    for k in range(n):
        R = random_rotation(rng)
        exp_a = np.array([0.0, 0.0, -1.0])
        exp_b = np.array([1.0, 0.0, 0.0]) if k % 3 else np.array([-1.0, 0.0, 0.0])  # torso: up
        if k % 4 == 3:  # any expected pair, not only perpendicular
            exp_a, exp_b = unit_rows(rng, 2)
        noise = rng.normal(scale=0.03, size=(2, 3)) if k % 2 else np.zeros((2, 3))
        scale = rng.uniform(0.8, 1.2, size=2)
        a.append(scale[0] * (R.T @ exp_a) + noise[0])
        b.append(scale[1] * (R.T @ exp_b) + noise[1])
        ea.append(exp_a)
        eb.append(exp_b)
    R_out = [limb_from_sensor(*args) for args in zip(a, b, ea, eb, strict=True)]
    write(
        "mocap.limb_from_sensor",
        "random",
        "24 random mountings: poses H/V (and a torso whose bone points up in V, and arbitrary "
        "expected pairs), readings of length 0.8-1.2, half with 0.03 g of noise (not "
        "perpendicular).",
        {"a": a, "b": b, "expect_a": ea, "expect_b": eb},
        {
            "R_limb_from_sensor": R_out,
            "angle_ab_deg": [angle_deg(x, y) for x, y in zip(a, b, strict=True)],
        },
    )
    # the design's own formula, exactly perpendicular readings
    a2 = unit_rows(rng, 8)
    b2 = np.cross(a2, unit_rows(rng, 8))
    b2 /= np.linalg.norm(b2, axis=1, keepdims=True)
    write(
        "mocap.limb_from_sensor",
        "perpendicular",
        "Perpendicular unit readings with the default poses: R = [b, -a x b, -a]^T exactly.",
        {"a": a2, "b": b2, "expect_a": [[0, 0, -1.0]] * 8, "expect_b": [[1.0, 0, 0]] * 8},
        {
            "R_limb_from_sensor": [
                np.array([y, -np.cross(x, y), -x]) for x, y in zip(a2, b2, strict=True)
            ],
            "angle_ab_deg": [90.0] * 8,
        },
    )
    R_true = random_rotation(rng)
    cases = []
    for std_b, tilt in ((0.002, 0.0), (0.08, 0.0), (0.002, 0.3)):
        sa = (R_true.T @ [0, 0, -1.0]) + rng.normal(scale=0.002, size=(40, 3))
        gb = np.array([np.cos(tilt), 0.0, -np.sin(tilt)])
        sb = (R_true.T @ gb) + rng.normal(scale=std_b, size=(40, 3))
        cases.append((sa, sb))
    for i, (sa, sb) in enumerate(cases):
        cal = mounting_calibration(sa, sb)
        write(
            "mocap.mounting_calibration",
            ["good", "shaky_second_pose", "poses_17_deg_off"][i],
            "Mounting calibration from 40 frames per pose: the rotation and its quality figures, "
            "in the shape the session document stores (and its problems, word for word).",
            {"samples_a": sa, "samples_b": sb, "expect_a": [0, 0, -1.0], "expect_b": [1.0, 0, 0]},
            # the calibration as the session document stores it (accmocap.session.document)
            cal.to_dict(),
        )


def orientation(rng: np.random.Generator) -> None:
    special = np.array(
        [
            [0, 0, -1.0],  # at rest: identity
            [0, 0, 1.0],  # antipode: the x axis keeps the heading
            [1e-9, 0, 1.0],  # near the antipode
            [0, -1e-12, 1.0],
            [3e-8, 4e-8, 1.0],
            [1.0, 0, 0],  # pose V
            [0, 0.5, 0],
            [0, 0, 0],  # no direction: identity
            [0, 0, -9.81],
            [1e-200, 1e-200, 1e-200],
        ]
    )
    write(
        "mocap.global_from_limb",
        "special",
        "At rest, exactly and nearly at the antipode (no flip, no NaN), pose V, horizontal, the "
        "zero vector (identity), m/s^2 and tiny vectors.",
        {"a_limb": special, "twist_rad": [0.0] * len(special)},
        {"R": global_from_limb(special).reshape(-1, 9)},
    )
    a = rng.normal(size=(48, 3)) * rng.uniform(0.3, 2.0, size=(48, 1))
    theta = rng.uniform(-np.pi, np.pi, size=48)
    theta[:4] = [0.0, np.pi, -np.pi, 2.5 * np.pi]
    write(
        "mocap.global_from_limb",
        "random_twist",
        "48 random readings with twists about the vertical (including +-pi and 2.5 pi).",
        {"a_limb": a, "twist_rad": theta},
        {"R": global_from_limb(a, theta).reshape(-1, 9)},
    )


def twist(rng: np.random.Generator) -> None:
    kt = [0.0, 1.0, 1.5, 3.0, 3.2]
    kv = np.radians([170.0, -170.0, -100.0, 175.0, 10.0])
    t = np.concatenate([[-1.0, 0.0, 3.2, 4.0], np.sort(rng.uniform(0, 3.2, size=40))])
    write(
        "mocap.twist_at",
        "across_180",
        "Five keys crossing +-180 degrees (taken the short way), before, at and after the keys.",
        {"key_t_s": kt, "key_rad": kv, "t_s": t},
        {"twist_rad": twist_at(kt, kv, t)},
    )
    write(
        "mocap.twist_at",
        "one_and_no_key",
        "One key holds everywhere (wrapped to [-pi, pi)).",
        {"key_t_s": [2.0], "key_rad": [4.0], "t_s": [0.0, 2.0, 9.0]},
        {"twist_rad": twist_at([2.0], [4.0], [0.0, 2.0, 9.0])},
    )


def chain(rng: np.random.Generator) -> None:
    parents = [-1, 0, 1, 2, 0, 4, 5]  # torso, right arm (3), left arm (2)... a 7-bone body
    length = [0.5, 0.3, 0.27, 0.09, 0.3, 0.27, 0.09]
    offset = [[0, 0, 1.0], [0, -0.18, 0], [0, 0, 0], [0, 0, 0], [0, 0.18, 0], [0, 0, 0], [0, 0, 0]]
    R = global_from_limb(rng.normal(size=(6, 7, 3)), rng.uniform(-3, 3, size=(6, 7)))
    start, end = chain_positions(R, parents, length, offset, root_m=[0.1, 0.2, 0.0])
    write(
        "mocap.chain_positions",
        "upper_body",
        "Six frames of a 7-bone upper body with random orientations; shoulder offsets in the "
        "torso's frame.",
        {
            "R": R.reshape(6, 63),
            "parents": parents,
            "length_m": length,
            "offset_m": offset,
            "root_m": [0.1, 0.2, 0.0],
        },
        {"start": start.reshape(6, 21), "end": end.reshape(6, 21)},
    )


def lowpass(rng: np.random.Generator) -> None:
    fs = 59.3
    t = np.arange(240) / fs
    x = 0.8 * np.sin(2 * np.pi * 0.7 * t) + 0.2 * rng.normal(size=t.size) - 0.3
    x[100:110] += 1.5  # a knock
    write(
        "mocap.lowpass",
        "noisy_wave",
        "A 0.7 Hz wave with noise and a knock at 59.3 Hz frames, 6 Hz cut-off: causal (live) and "
        "zero-phase (recordings), both starting in steady state.",
        {"x": x, "cutoff_hz": 6.0, "frame_hz": fs},
        {"causal": lowpass_causal(x, 6.0, fs), "zero_phase": lowpass_zero_phase(x, 6.0, fs)},
    )
    y = np.full(30, 0.93)
    write(
        "mocap.lowpass",
        "constant",
        "A constant passes unchanged (no start-up transient), at a 2 Hz cut-off, 60 Hz.",
        {"x": y, "cutoff_hz": 2.0, "frame_hz": 60.0},
        {"causal": lowpass_causal(y, 2.0, 60.0), "zero_phase": lowpass_zero_phase(y, 2.0, 60.0)},
    )


def reliable(rng: np.random.Generator) -> None:
    a = np.vstack(
        [
            [[0, 0, -1.0], [0, 0, -1.15], [0, 0.5, 0], [0, 0, -2.0], [0, 0, 0]],
            unit_rows(rng, 20) * rng.uniform(0.5, 1.5, size=(20, 1)),
        ]
    )
    write(
        "mocap.reliability",
        "magnitudes",
        "Reliability 1 at 1 g, 0.5 at 0.15 g off, 0 from 0.3 g off; random magnitudes 0.5-1.5 g.",
        {"a": a},
        {"reliability": reliability(a), "accel_error_g": accel_error_g(a)},
    )


def range_apply(rng: np.random.Generator) -> None:
    sensors = []
    for i in range(5):
        m = np.eye(3) * rng.uniform(1.3, 1.7) + rng.normal(scale=0.02, size=(3, 3))
        sensors.append(
            {
                "index": i,
                "offset_fs": rng.normal(scale=0.05, size=3).tolist(),
                "matrix_g_per_fs": ((m + m.T) / 2).tolist(),
            }
        )
    cal_dict = {"version": 1, "method": "ellipsoid", "sensors": sensors, "source": {}}
    values = rng.normal(scale=0.6, size=(12, 15))
    out = RangeCalibration.from_dict(cal_dict).apply(values)
    write(
        "mocap.range_apply",
        "five_sensors",
        "A range calibration (the JSON `accmocap calibrate-range` writes) applied to 12 frames.",
        {"calibration": cal_dict, "values": values},
        {"values_g": out},
    )


def main() -> None:
    rng = np.random.default_rng(2006)
    mounting(rng)
    orientation(rng)
    twist(rng)
    chain(rng)
    lowpass(rng)
    reliable(rng)
    range_apply(rng)


if __name__ == "__main__":
    main()
