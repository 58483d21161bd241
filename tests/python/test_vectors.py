"""Runs every cross-language test vector in shared/vectors against the Python implementation.

The TypeScript twin is web/src/vectors.test.ts; both hold their side to the same files
(DESIGN.md section 3). The format is in shared/vectors/README.md.

To add a kind: write its adapter (input dict, vectors folder) -> output dict, and add one line
to KINDS. A vector whose kind is not in KINDS is skipped, with the kind named in the reason.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import soundfile as sf
from accmocap import mocap
from accmocap.board_profile import board_from_dict
from accmocap.decode import DecodeError, decode_file
from accmocap.mocap.ground import ground_lift_m
from accmocap.mocap.inclination import inclination_deg
from accmocap.session.document import SessionDocument
from session_twin import build_document, read_document

VECTORS_DIR = Path(__file__).resolve().parents[2] / "shared" / "vectors"
SCHEMA_PATH = VECTORS_DIR / "vector.schema.json"
VECTOR_FILES = sorted(p for p in VECTORS_DIR.rglob("*.json") if p != SCHEMA_PATH)

Adapter = Callable[[dict[str, Any], Path], dict[str, Any]]


def _wav_read(inp: dict[str, Any], vectors_dir: Path) -> dict[str, Any]:
    data, rate = sf.read(vectors_dir / inp["file"], dtype="float64", always_2d=True)
    return {
        "sample_rate_hz": rate,
        "channels": data.shape[1],
        "frames": data.shape[0],
        "data": data.T,
    }


def _demux_decode(inp: dict[str, Any], vectors_dir: Path) -> dict[str, Any]:
    board = board_from_dict(inp["board"]) if "board" in inp else None
    try:
        result = decode_file(vectors_dir / inp["file"], board=board)
    except DecodeError as exc:
        if "which sync edge starts the cycle" not in str(exc):
            raise
        return {"frames": 0, "refused": True}
    r = result.report
    return {
        "frames": len(result),
        "refused": False,
        "start_edge": r["start_edge"]["decided_by"],
        "data_polarity_from": r["data_polarity_from"],
        "t_s": result.t_s,
        "values": result.values,
        "flags": result.flags.tolist(),
        "swapped_channels": r["swapped_channels"],
        "sync_polarity": r["sync_polarity"],
        "data_polarity": r["data_polarity"],
        "coupling_order": r["coupling"]["order"],
        "ringing_corrected": r["ringing_corrected"],
        "gaps": len(r["gaps"]),
    }


def _limb_from_sensor(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    rows = zip(inp["a"], inp["b"], inp["expect_a"], inp["expect_b"], strict=True)
    a_b = zip(inp["a"], inp["b"], strict=True)
    return {
        "R_limb_from_sensor": [mocap.limb_from_sensor(*r) for r in rows],
        "angle_ab_deg": [mocap.mounting.angle_deg(a, b) for a, b in a_b],
    }


def _mounting_calibration(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    c = mocap.mounting_calibration(
        inp["samples_a"], inp["samples_b"], inp["expect_a"], inp["expect_b"]
    )
    return c.to_dict()  # exactly as the session document stores it (accmocap.session.document)


def _chain_positions(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    B = len(inp["parents"])
    R = np.asarray(inp["R"], float).reshape(-1, B, 3, 3)
    start, end = mocap.chain_positions(
        R, inp["parents"], inp["length_m"], inp["offset_m"], inp["root_m"]
    )
    return {"start": start.reshape(-1, 3 * B), "end": end.reshape(-1, 3 * B)}


def _clip_bone_rotation(inp: dict[str, Any]) -> np.ndarray:
    from accmocap.clips.keys import ClipKeys
    from accmocap.clips.mapping import rig_rotations

    dirs = np.asarray(inp["rest_dir"], float)
    J = len(dirs)
    keys = ClipKeys(
        [f"j{j}" for j in range(J)],
        [-1] * J,
        1.0,
        np.zeros((J, 3)),
        dirs,
        np.asarray(inp["quat_xyzw"], np.float32)[None],
        np.zeros((1, 3), np.float32),
    )
    R, _ = rig_rotations(
        keys, {f"j{j}": f"b{j}" for j in range(J)}, [f"b{j}" for j in range(J)], np.zeros(1)
    )
    return R[0].reshape(J, 9)


def _lowpass(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    x, fc, fs = inp["x"], inp["cutoff_hz"], inp["frame_hz"]
    return {
        "causal": mocap.lowpass_causal(x, fc, fs),
        "zero_phase": mocap.lowpass_zero_phase(x, fc, fs),
    }


def _range_apply(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.range_cal import RangeCalibration

    cal = RangeCalibration.from_dict(inp["calibration"])
    return {"values_g": cal.apply(np.asarray(inp["values"], float))}


def _hanging_problem(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.mounting import hanging_fraction, hanging_problem

    cases = zip(inp["bone"], inp["R_limb_from_sensor"], inp["expect_b"], strict=True)
    out: dict[str, list[Any]] = {"hanging_fraction": [], "problem": []}
    for bone, R, expect_b in cases:
        f = hanging_fraction(R, inp["a"])
        out["hanging_fraction"].append(f)
        out["problem"].append(hanging_problem(bone, expect_b, f))
    return out


def _accel_curves(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap import peaks

    p, fs = inp["p_m"], inp["frame_hz"]
    return {
        "sensor_g": peaks.sensor_curve_g(inp["a_g"]),
        "accel_mps2": peaks.point_accel_magnitude_mps2(p, fs),
        "specific_force_g": peaks.point_specific_force_g(p, fs),
    }


def _turn_curves(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap import peaks

    fs, th, sh = inp["frame_hz"], inp["turn_hz"], inp["smooth_hz"]
    rot = np.asarray(inp["bone_rot"], float).reshape(-1, 3, 3)
    f = peaks.bone_specific_force_g(inp["p_m"], rot, fs)
    return {
        "bone_force_g": f,
        "bone_turn": peaks.turn_curve(f, fs, th, sh),
        "sensor_turn": peaks.turn_curve(inp["a_g"], fs, th, sh),
    }


def _peaks(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.peaks import PeakSettings, find_curve_peaks

    keys = ("smooth_hz", "min_spacing_s", "noise_factor", "relative_prominence", "min_prominence")
    pk = find_curve_peaks(
        inp["x"], inp["frame_hz"], settings=PeakSettings(**{k: inp[k] for k in keys})
    )
    return {
        "index": pk.index,
        "t_s": pk.t_s,
        "height": pk.height,
        "prominence": pk.prominence,
        "noise_floor": pk.noise_floor,
        "threshold": pk.threshold,
    }


def _warp(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.warp import linear_warp, smooth_warp

    kt, ks, t = inp["take_t"], inp["source_t"], inp["t"]
    return {"linear": linear_warp(kt, ks, t), "smooth": smooth_warp(kt, ks, t)}


def _through_ends(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.warp import linear_warp, smooth_warp, through_ends

    kt, ks = through_ends(inp["take_t"], inp["source_t"], inp["dense_t"], inp["dense_s"])
    t = inp["t"]
    return {
        "take_t": kt,
        "source_t": ks,
        "linear": linear_warp(kt, ks, t),
        "smooth": smooth_warp(kt, ks, t),
    }


def _propose_pairs(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.pairs import merge_pins, propose_pairs

    ta, tb = inp["take_t"], inp["anim_t"]
    pr = propose_pairs(ta, inp["take_prominence"], tb, inp["anim_prominence"], inp["tolerance_s"])
    proposed = [(ta[i], tb[j]) for i, j in pr]
    merged = merge_pins(proposed, [tuple(p) for p in inp["pins"]], inp["min_gap_s"])
    return {
        "take_index": [i for i, _ in pr],
        "anim_index": [j for _, j in pr],
        "merged_take_t": [m[0] for m in merged],
        "merged_source_t": [m[1] for m in merged],
        "merged_pinned": [m[2] for m in merged],
    }


def _dtw(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap import dtw

    t = np.asarray(inp["t"], float)
    m, c = np.asarray(inp["measured"], float).T, np.asarray(inp["synthesised"], float).T
    src, S = np.asarray(inp["source_t"], float), inp["duration_s"]
    pins = [tuple(p) for p in inp["pins"]]
    clip_t, clip = np.asarray(inp["clip_t"], float), np.asarray(inp["clip"], float)

    def shown(s: np.ndarray) -> np.ndarray:  # the clip "resynthesised": interpolated at s
        return np.column_stack([np.interp(s, clip_t, ch) for ch in clip])

    offset = dtw.banded_dtw(
        m, c, inp["band"], [tuple(a) for a in inp["anchors"]], inp["step_penalty"]
    )
    pin_rows = [(int(r), s) for r, s in inp["pin_rows"]]
    end_s, end_row = inp.get("latest_end_s"), inp.get("latest_end_row")
    one, r0, r1 = dtw.dtw_pass(
        t,
        m,
        c,
        src,
        S,
        pin_rows,
        inp["band"],
        inp["step_penalty"],
        inp["smooth_hz"],
        (None, end_row),
    )
    kt, ks, _ = dtw.dtw_warp_from_curves(t, m, c, src, S, pins, inp["band_s"], latest_end_s=end_s)
    kt2, ks2, passes = dtw.dtw_warp_from_curves(
        t, m, c, src, S, pins, inp["band_s"], resynthesise=shown, latest_end_s=end_s
    )
    return {
        "offset": offset,
        "pass_source_t": one,
        "pass_r0": r0,
        "pass_r1": r1,
        "knots_take_t": kt,
        "knots_source_t": ks,
        "settled_take_t": kt2,
        "settled_source_t": ks2,
        "passes": passes,
    }


def _dtw_polish(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.dtw_polish import polished_warp_from_curves

    t = np.asarray(inp["t"], float)
    clip_t, clip, pace = (
        np.asarray(inp["clip_t"], float),
        np.asarray(inp["clip"], float),
        inp["pace"],
    )

    def shown(s: np.ndarray) -> np.ndarray:  # the clip's curves, scaled by the speed squared
        speed2 = (np.gradient(s, t) / pace) ** 2
        return np.column_stack([2.0 * np.interp(s, clip_t, ch) * speed2 for ch in clip])

    kt, ks, passes = polished_warp_from_curves(
        t,
        np.asarray(inp["measured"], float).T,
        np.asarray(inp["source_t"], float),
        inp["duration_s"],
        [tuple(p) for p in inp["pins"]],
        shown,
        inp.get("earliest_start_s"),
        inp.get("latest_end_s"),
        tuple(inp.get("eases", (False, False))),
        inp.get("rest_beyond_s", 0.0),
    )
    return {"knots_take_t": kt, "knots_source_t": ks, "passes": passes}


def _auto_pairs(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.dtw_polish import soft_clip
    from accmocap.retime.retime import auto_pairs_from

    t = np.asarray(inp["t"], float)
    clip_t, clip, pace = (
        np.asarray(inp["clip_t"], float),
        np.asarray(inp["clip"], float),
        inp["pace"],
    )

    def shown(s: np.ndarray) -> np.ndarray:  # the clip's curves, scaled by the speed squared
        speed2 = (np.gradient(s, t) / pace) ** 2
        return soft_clip(np.column_stack([2.0 * np.interp(s, clip_t, ch) * speed2 for ch in clip]))

    by = inp["placed_by"]
    pairs = auto_pairs_from(
        t,
        np.asarray(inp["measured"], float).T,
        shown,
        inp["rate_hz"],
        inp["duration_s"],
        inp["start_s"],
        inp["end_s"],
        [tuple(p) for p in inp["pins"]],
        None if by is None else np.asarray(by, float),
    )
    return {
        "take_t": [p[0] for p in pairs],
        "source_t": [p[1] for p in pairs],
        "pinned": [p[2] for p in pairs],
    }


def _dtw_span(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.mocap.dtw_span import dtw_from_curves

    t = np.asarray(inp["t"], float)
    clip_t, clip, pace = (
        np.asarray(inp["clip_t"], float),
        np.asarray(inp["clip"], float),
        inp["pace"],
    )

    def shown(s: np.ndarray) -> np.ndarray:  # the clip's curves, scaled by the speed squared
        speed2 = (np.gradient(s, t) / pace) ** 2
        return np.column_stack([2.0 * np.interp(s, clip_t, ch) * speed2 for ch in clip])

    r = dtw_from_curves(
        t,
        np.asarray(inp["measured"], float).T,
        inp["duration_s"],
        [tuple(p) for p in inp["pins"]],
        shown,
        clip.T,
        inp["key_hz"],
        eases=tuple(inp.get("eases", (False, False))),
        rest_beyond_s=inp.get("rest_beyond_s", 0.0),
    )
    lo, hi = r["ends"]
    return {
        "knots_take_t": r["take_t"],
        "knots_source_t": r["source_t"],
        "passes": r["passes"],
        "spans": [list(x) for x in r["spans"]],
        "earliest_start_row": -1 if lo is None else lo,
        "latest_end_row": -1 if hi is None else hi,
        "span": list(r["span"]),
    }


def _source_clock(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from accmocap.retime.retime import points_on_source_clock

    pts = np.asarray(inp["points"], float)
    out = points_on_source_clock(pts.reshape(len(pts), inp["K"], 3), inp["fps"], inp["pace"])
    return {
        "smoothed": out is not None,
        "points": pts if out is None else out.reshape(len(pts), -1),
    }


def _cubic_spline(inp: dict[str, Any], _: Path) -> dict[str, Any]:
    from scipy.interpolate import CubicSpline  # what accmocap.retime.animation uses

    y = np.asarray(inp["y"], float)
    key_t = np.arange(len(y)) / inp["rate_hz"]
    x = np.clip(np.asarray(inp["x"], float), 0.0, key_t[-1])
    return {"values": CubicSpline(key_t, y, axis=0)(x)}


# kind -> adapter. One line per kind.
KINDS: dict[str, Adapter] = {
    "mocap.inclination_deg": lambda inp, _: {"inclination_deg": inclination_deg(inp["a"])},
    "wav.read": _wav_read,
    "demux.decode": _demux_decode,
    "mocap.limb_from_sensor": _limb_from_sensor,
    "mocap.mounting_calibration": _mounting_calibration,
    "mocap.global_from_limb": lambda inp, _: {
        "R": mocap.global_from_limb(inp["a_limb"], inp["twist_rad"]).reshape(-1, 9)
    },
    "mocap.twist_at": lambda inp, _: {
        "twist_rad": mocap.twist_at(inp["key_t_s"], inp["key_rad"], inp["t_s"])
    },
    "mocap.chain_positions": _chain_positions,
    "mocap.lowpass": _lowpass,
    "mocap.reliability": lambda inp, _: {
        "reliability": mocap.reliability(inp["a"]),
        "accel_error_g": mocap.accel_error_g(inp["a"]),
    },
    "mocap.range_apply": _range_apply,
    "mocap.clip_bone_rotation": lambda inp, _: {"R": _clip_bone_rotation(inp)},
    "mocap.hanging_problem": _hanging_problem,
    "mocap.ground_lift": lambda inp, _: {
        "lift_m": ground_lift_m(
            np.asarray(inp["start"], float).reshape(len(inp["start"]), inp["bones"], 3),
            np.asarray(inp["end"], float).reshape(len(inp["end"]), inp["bones"], 3),
        )
    },
    "mocap.accel_curves": _accel_curves,
    "mocap.peaks": _peaks,
    "mocap.warp": _warp,
    "mocap.through_ends": _through_ends,
    "mocap.propose_pairs": _propose_pairs,
    "mocap.dtw": _dtw,
    "mocap.dtw_polish": _dtw_polish,
    "mocap.dtw_span": _dtw_span,
    "mocap.auto_pairs": _auto_pairs,
    "mocap.cubic_spline": _cubic_spline,
    "mocap.turn_curves": _turn_curves,
    "retime.source_clock": _source_clock,
    "session.read": lambda inp, _: read_document(inp["document"], inp["t_s"]),
    "session.write": lambda inp, _: {"document": build_document(inp)},
}


# --- schema check: the subset of JSON Schema that vector.schema.json uses --------------------

_JSON_TYPES: dict[str, Callable[[Any], bool]] = {
    "object": lambda v: isinstance(v, dict),
    "string": lambda v: isinstance(v, str),
    "number": lambda v: isinstance(v, int | float) and not isinstance(v, bool),
}
_KEYWORDS = {"$schema", "$id", "$comment", "title", "description", "type", "required"}
_KEYWORDS |= {"additionalProperties", "properties", "pattern", "minLength", "minimum"}
_KEYWORDS |= {"minProperties"}


def schema_errors(value: Any, schema: dict[str, Any], where: str = "$") -> list[str]:
    """Errors of `value` against `schema`; raises on a keyword this checker does not know, so a
    schema change cannot be silently ignored."""
    unknown = set(schema) - _KEYWORDS
    if unknown:
        raise AssertionError(f"vector.schema.json uses {sorted(unknown)}: teach schema_errors them")
    if "type" in schema and not _JSON_TYPES[schema["type"]](value):
        return [f"{where}: should be {schema['type']}, is {type(value).__name__}"]
    errors: list[str] = []
    if isinstance(value, dict):
        errors += [f"{where}: missing {k!r}" for k in schema.get("required", []) if k not in value]
        properties = schema.get("properties", {})
        for key, item in value.items():
            if key in properties:
                errors += schema_errors(item, properties[key], f"{where}.{key}")
            elif schema.get("additionalProperties", True) is False:
                errors.append(f"{where}: unexpected key {key!r}")
        if len(value) < schema.get("minProperties", 0):
            errors.append(f"{where}: needs at least {schema['minProperties']} keys")
    if isinstance(value, str):
        if "pattern" in schema and not re.search(schema["pattern"], value):
            errors.append(f"{where}: {value!r} does not match {schema['pattern']}")
        if len(value) < schema.get("minLength", 0):
            errors.append(f"{where}: shorter than {schema['minLength']}")
    if _JSON_TYPES["number"](value) and value < schema.get("minimum", -math.inf):
        errors.append(f"{where}: {value} is below {schema['minimum']}")
    return errors


# --- comparison: README "Comparing" ----------------------------------------------------------


def assert_matches(actual: Any, expected: Any, tol: dict[str, float], where: str = "") -> None:
    """Raises AssertionError, naming the first place where `actual` differs from `expected`."""
    abs_tol, rel_tol = tol["abs"], tol.get("rel", 0.0)
    if isinstance(expected, dict):
        for key, item in expected.items():
            assert key in actual, f"{where}.{key}: missing from the output"
            assert_matches(actual[key], item, tol, f"{where}.{key}")
    elif isinstance(expected, list) and all(e is None or _is_number(e) for e in expected):
        want = np.array([math.nan if e is None else e for e in expected], dtype=np.float64)
        got = np.asarray(actual, dtype=np.float64).reshape(-1)
        assert got.shape == want.shape, f"{where}: {got.size} values, expected {want.size}"
        ok = np.where(
            np.isnan(want), np.isnan(got), np.abs(got - want) <= abs_tol + rel_tol * np.abs(want)
        )
        if not ok.all():
            bad = np.flatnonzero(~ok)
            i = int(bad[0])
            raise AssertionError(
                f"{where}[{i}]: got {float(got[i])!r}, expected {float(want[i])!r} (abs {abs_tol}, rel {rel_tol});"
                f" {bad.size} of {want.size} values differ"
            )
    elif isinstance(expected, list):
        assert len(actual) == len(expected), (
            f"{where}: length {len(actual)}, expected {len(expected)}"
        )
        for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
            assert_matches(a, e, tol, f"{where}[{i}]")
    elif expected is None or _is_number(expected):
        assert_matches([actual], [expected], tol, where)
    else:
        assert actual == expected, f"{where}: got {actual!r}, expected {expected!r}"


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


# --- the tests -------------------------------------------------------------------------------


def test_shared_vectors_exist() -> None:
    assert VECTOR_FILES, f"no test vectors in {VECTORS_DIR}: the cross-language check ran nothing"


@pytest.mark.parametrize(
    "path", VECTOR_FILES, ids=[str(p.relative_to(VECTORS_DIR)) for p in VECTOR_FILES]
)
def test_vector(path: Path) -> None:
    vector = json.loads(path.read_text())
    errors = schema_errors(vector, json.loads(SCHEMA_PATH.read_text()))
    assert not errors, f"{path.name} breaks vector.schema.json: " + "; ".join(errors)
    assert path.relative_to(VECTORS_DIR).as_posix() == f"{vector['kind']}/{vector['name']}.json", (
        "a vector lives at <kind>/<name>.json"
    )
    adapter = KINDS.get(vector["kind"])
    if adapter is None:
        pytest.skip(f"kind {vector['kind']!r} has no Python implementation in KINDS")
    actual = adapter(vector["input"], VECTORS_DIR)
    assert_matches(actual, vector["expected"], vector["tolerance"], vector["name"])


def test_comparison_catches_a_wrong_value() -> None:
    # The runner must fail on disagreement, not only pass on agreement.
    tol = {"abs": 1e-9}
    assert_matches({"x": [1.0, math.nan]}, {"x": [1.0 + 1e-10, None]}, tol)
    with pytest.raises(AssertionError, match=r"\.x\[1\]: got 2\.0"):
        assert_matches({"x": [1.0, 2.0]}, {"x": [1.0, 2.1]}, tol)
    with pytest.raises(AssertionError, match="NaN|nan"):
        assert_matches({"x": [0.0]}, {"x": [None]}, tol)
    with pytest.raises(AssertionError, match="missing"):
        assert_matches({}, {"x": 1}, tol)


def test_schema_check_catches_a_bad_vector() -> None:
    schema = json.loads(SCHEMA_PATH.read_text())
    bad = {"kind": "Inclination", "name": "x", "description": "", "input": {}, "expected": {}}
    errors = " ".join(schema_errors(bad, schema))
    assert "missing 'tolerance'" in errors
    assert "does not match" in errors  # kind
    assert "shorter than 1" in errors  # description
    assert "at least 1 keys" in errors  # expected


@pytest.mark.parametrize(
    "path", sorted((VECTORS_DIR / "session.write").glob("*.json")), ids=lambda p: p.name
)
def test_the_server_reads_what_the_web_writes_unchanged(path: Path) -> None:
    # web/src/vectors.test.ts holds the web's document to this expected value; here the server's
    # model reads it back key for key (no default added, nothing dropped or renamed)
    written = json.loads(path.read_text())["expected"]["document"]
    assert SessionDocument.model_validate(written).model_dump(mode="json") == written
