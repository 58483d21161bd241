"""Every knob of the simulator, its default and unit, and the named sound-card profiles.

A profile is a partial dict over these parameters (DESIGN.md section 4: "named sound-card profiles
pin the impairments of section 1"); ``--set key=value`` overrides any of them on top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from accmocap.board_profile import default_board
from accmocap.errors import UserError

_BOARD = default_board()


@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    unit: str
    kind: str  # "float", "int", "bool", "str", "choice", "float_or_off", "float_or_random"
    help: str
    choices: tuple[str, ...] = ()


PARAMS: tuple[Param, ...] = (
    # --- the recorder / sound card ---
    Param("sample_rate", 48000, "Hz", "int", "sample rate of the written WAV"),
    Param("src_from_hz", 0, "Hz", "int", "card's own rate before sample-rate conversion (0: none)"),
    Param("oversample", 4, "x", "int", "board rendered at this multiple of the card rate"),
    Param("aa_cutoff", 0.46, "x card rate", "float", "anti-aliasing FIR -6 dB point (0: none)"),
    Param("aa_width", 0.04, "x card rate", "float", "anti-aliasing FIR transition width"),
    Param("aa_atten_db", 90.0, "dB", "float", "anti-aliasing FIR stop-band attenuation"),
    Param("hp_hz", 0.0, "Hz", "float", "analog AC-coupling corner (0: DC coupled)"),
    Param("hp_order", 1, "", "int", "AC-coupling order, 1 or 2"),
    Param("hp_q", 0.7071, "", "float", "Q of the 2nd-order coupling (0.7071: Butterworth)"),
    Param("hp2_hz", 0.0, "Hz", "float", "codec's digital 1st-order DC blocker (0: none)"),
    Param("gain", 1.0, "x", "float", "input gain; 1 maps the board to ~50 % of full scale"),
    Param("noise_dbfs", None, "dBFS rms", "float_or_off", "white noise floor (off: none)"),
    Param("encoding", "FLOAT", "", "choice", "WAV sample format", ("PCM_16", "PCM_24", "FLOAT")),
    Param(
        "imbalance_db",
        0.0,
        "dB",
        "float",
        "left channel's gain over the right's (a balance control, mismatched codec inputs)",
    ),
    Param("invert_left", False, "", "bool", "board's left (data) output inverted, before any swap"),
    Param(
        "invert_right", False, "", "bool", "board's right (sync) output inverted, before any swap"
    ),
    Param("swap", False, "", "bool", "left and right channels swapped in the file"),
    Param("drop_rate_per_min", 0.0, "1/min", "float", "dropped runs of samples per minute"),
    Param("repeat_rate_per_min", 0.0, "1/min", "float", "repeated runs of samples per minute"),
    Param("run_min_samples", 20, "samples", "int", "shortest dropped/repeated run"),
    Param("run_max_samples", 400, "samples", "int", "longest dropped/repeated run"),
    Param("silence_at_s", 0.0, "s", "float", "start of a pulled-cable silence"),
    Param("silence_s", 0.0, "s", "float", "length of the silence (0: none)"),
    Param("preroll_s", 1.0, "s", "float", "card runs this long before the file starts"),
    # --- the board ---
    Param("clock_offset", None, "fraction", "float_or_random", "555 offset from 60 Hz (random)"),
    Param("clock_offset_max", 0.05, "fraction", "float", "range of the random clock offset"),
    Param("drift", 0.01, "fraction", "float", "peak slow wander of the cycle rate"),
    Param("drift_period_s", 40.0, "s", "float", "typical period of the wander"),
    Param("jitter", 0.001, "x slot", "float", "rms jitter of every slot edge"),
    # the board's voltages default to the project's own board (shared/boards/accmocap-v1.json)
    Param(
        "supply_volts", _BOARD.supply_volts, "V", "float", "board supply; the sync swings 0 V..this"
    ),
    Param(
        "zero_g_volts",
        None,
        "V",
        "float_or_off",
        "sensors' zero g (off: half the supply, ratiometric)",
    ),
    Param(
        "reference_volts", _BOARD.reference_volts, "V", "float", "the stabilised level in slot 15"
    ),
    Param("sensor_volts_per_g", _BOARD.sensor_volts_per_g, "V/g", "float", "sensor sensitivity"),
    Param("offset_err_g", 0.1, "g", "float", "per-axis offset errors drawn within +-this"),
    Param("range_err", 0.1, "fraction", "float", "per-axis range errors drawn within +-this"),
    Param("cross_axis", 0.0, "fraction", "float", "cross-axis terms drawn within +-this"),
    Param("sensor_noise_g", 0.0005, "g rms", "float", "sensor noise per slot sample"),
    Param("sensor_bw_hz", 100.0, "Hz", "float", "sensor one-pole bandwidth (0: unlimited)"),
    # --- the motion ---
    Param("truth_hz", 480.0, "Hz", "float", "rows per second of truth.csv"),
    Param("bones", "", "", "str", "BVH bones for the 5 sensors, A,B,C,D,E (default: guessed)"),
    Param("bvh_scale", 0.0, "m/unit", "float", "BVH length unit (0: standing height 1.7 m)"),
    Param("speed", 1.0, "x", "float", "BVH playback speed (0.25: four times slower)"),
    Param(
        "bvh_smooth_hz", 8.0, "Hz", "float", "low-pass of BVH positions before p'' (motion time)"
    ),
)

PARAMS_BY_NAME: dict[str, Param] = {p.name: p for p in PARAMS}

PROFILES: dict[str, dict[str, Any]] = {
    # An ideal card: DC coupled, no anti-aliasing filter, no noise, float. The board's own
    # imperfections (clock, sensor errors, sensor noise) still apply.
    "ideal": {
        "sample_rate": 48000,
        "oversample": 1,
        "aa_cutoff": 0.0,
        "hp_hz": 0.0,
        "noise_dbfs": None,
        "encoding": "FLOAT",
    },
    # A laptop line-in: coupling capacitor ~5 Hz plus the codec's ~2 Hz DC blocker.
    "laptop": {
        "sample_rate": 44100,
        "hp_hz": 5.0,
        "hp_order": 1,
        "hp2_hz": 2.0,
        "noise_dbfs": -85.0,
        "encoding": "PCM_16",
    },
    # A USB interface: two coupling stages (2nd-order Butterworth at 12 Hz), 24-bit.
    "usb": {
        "sample_rate": 48000,
        "hp_hz": 12.0,
        "hp_order": 2,
        "hp_q": 0.7071,
        "noise_dbfs": -95.0,
        "encoding": "PCM_24",
    },
    # An MP3 player's WAV recorder: 44.1 kHz codec resampled to 22.05 kHz, noisy, ~20 Hz coupling.
    "mp3": {
        "sample_rate": 22050,
        "src_from_hz": 44100,
        "hp_hz": 20.0,
        "hp_order": 1,
        "noise_dbfs": -65.0,
        "encoding": "PCM_16",
    },
    # A cheap recorder at 32 kHz with 2nd-order coupling.
    "mp3_32k": {
        "sample_rate": 32000,
        "hp_hz": 15.0,
        "hp_order": 2,
        "noise_dbfs": -70.0,
        "encoding": "PCM_16",
    },
    # The lowest rate the contract allows (DESIGN.md section 1: 8 kHz): a slot is ~8 samples.
    "lowrate": {
        "sample_rate": 8000,
        "hp_hz": 10.0,
        "hp_order": 2,
        "noise_dbfs": -75.0,
        "encoding": "PCM_16",
    },
}


def parameter_table() -> list[dict[str, Any]]:
    """Every overridable parameter: name, default, unit, help (for --help and --set errors)."""
    return [
        {"name": p.name, "default": p.default, "unit": p.unit, "help": p.help, "kind": p.kind}
        for p in PARAMS
    ]


def describe_parameters() -> str:
    """One line per parameter, for ``accmocap simulate --help``."""
    lines = []
    for p in PARAMS:
        default = {None: "off" if p.kind == "float_or_off" else "random"}.get(p.default, p.default)
        unit = f" {p.unit}" if p.unit else ""
        choices = f" ({'|'.join(p.choices)})" if p.choices else ""
        lines.append(f"  {p.name}={default}{unit}{choices}: {p.help}")
    return "\n".join(lines)


def _valid_keys() -> str:
    return ", ".join(p.name for p in PARAMS)


def _parse_bool(name: str, value: Any) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)) and value in (0, 1):
        return bool(value)
    text = str(value).strip().lower()
    if text in ("1", "true", "yes", "on"):
        return True
    if text in ("0", "false", "no", "off"):
        return False
    raise UserError(f"--set {name}={value}: expected true or false")


def _parse_float(name: str, value: Any) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise UserError(f"--set {name}={value}: expected a number") from None
    if not math.isfinite(out):
        raise UserError(f"--set {name}={value}: expected a finite number")
    return out


def coerce(name: str, value: Any) -> Any:
    """One override, checked and converted to its parameter's type."""
    p = PARAMS_BY_NAME.get(name)
    if p is None:
        raise UserError(f"unknown simulator parameter {name!r}; valid keys: {_valid_keys()}")
    if p.kind == "float":
        return _parse_float(name, value)
    if p.kind == "int":
        f = _parse_float(name, value)
        if f != int(f):
            raise UserError(f"--set {name}={value}: expected a whole number")
        return int(f)
    if p.kind == "bool":
        return _parse_bool(name, value)
    if p.kind == "choice":
        text = str(value).strip().upper()
        if text not in p.choices:
            raise UserError(f"--set {name}={value}: expected one of {', '.join(p.choices)}")
        return text
    if p.kind == "float_or_off":
        if value is None or str(value).strip().lower() in ("off", "none", ""):
            return None
        return _parse_float(name, value)
    if p.kind == "float_or_random":
        if value is None or str(value).strip().lower() in ("random", "none", ""):
            return None
        return _parse_float(name, value)
    return str(value)


def resolve(profile: str, overrides: dict[str, Any] | None) -> dict[str, Any]:
    """Defaults, then the profile, then the overrides; every value checked."""
    if profile not in PROFILES:
        raise UserError(f"unknown profile {profile!r}; choose one of {', '.join(PROFILES)}")
    params = {p.name: p.default for p in PARAMS}
    params.update(PROFILES[profile])
    for name, value in (overrides or {}).items():
        params[name] = coerce(name, value)
    _check(params)
    return params


def parse_set_options(items: list[str] | None) -> dict[str, Any]:
    """``["hp_hz=12", "swap=1"]`` -> checked overrides; a malformed item is a UserError."""
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"--set {item}: write key=value; valid keys: {_valid_keys()}")
        key, value = item.split("=", 1)
        key = key.strip()
        out[key] = coerce(key, value.strip())
    return out


def _check(p: dict[str, Any]) -> None:
    def need(cond: bool, msg: str) -> None:
        if not cond:
            raise UserError(msg)

    need(8000 <= p["sample_rate"] <= 192000, "sample_rate must be between 8000 and 192000 Hz")
    need(
        p["src_from_hz"] == 0 or 8000 <= p["src_from_hz"] <= 192000,
        "src_from_hz must be 0 (no conversion) or between 8000 and 192000 Hz",
    )
    need(1 <= p["oversample"] <= 16, "oversample must be between 1 and 16")
    need(0 <= p["aa_cutoff"] < 0.5, "aa_cutoff is a fraction of the card rate below 0.5 (0: none)")
    need(0 < p["aa_width"] < 0.5, "aa_width is a fraction of the card rate, e.g. 0.04")
    need(p["hp_hz"] >= 0 and p["hp2_hz"] >= 0, "hp_hz and hp2_hz must be >= 0 (0: off)")
    need(p["hp_order"] in (1, 2), "hp_order must be 1 or 2")
    need(p["hp_q"] > 0, "hp_q must be > 0 (0.7071 is Butterworth)")
    need(p["gain"] > 0, "gain must be > 0")
    need(p["noise_dbfs"] is None or p["noise_dbfs"] < 0, "noise_dbfs must be negative (or off)")
    need(
        p["drop_rate_per_min"] >= 0 and p["repeat_rate_per_min"] >= 0,
        "drop_rate_per_min and repeat_rate_per_min must be >= 0",
    )
    need(
        1 <= p["run_min_samples"] <= p["run_max_samples"],
        "need 1 <= run_min_samples <= run_max_samples",
    )
    need(p["silence_s"] >= 0 and p["silence_at_s"] >= 0, "silence_at_s and silence_s must be >= 0")
    need(p["preroll_s"] >= 0, "preroll_s must be >= 0")
    need(
        p["clock_offset"] is None or abs(p["clock_offset"]) < 0.5,
        "clock_offset is a fraction of 60 Hz, e.g. 0.08",
    )
    need(0 <= p["drift"] < 0.2 and p["drift_period_s"] > 0, "drift must be in [0, 0.2)")
    need(0 <= p["jitter"] < 0.05, "jitter is a fraction of a slot, e.g. 0.001")
    need(
        0 < p["reference_volts"] < p["supply_volts"],
        "reference_volts must lie between 0 and supply_volts",
    )
    need(
        p["zero_g_volts"] is None or 0 < p["zero_g_volts"] < p["supply_volts"],
        "zero_g_volts must lie between 0 and supply_volts (or off)",
    )
    need(0 < p["sensor_volts_per_g"] <= 10, "sensor_volts_per_g must be in (0, 10] V/g")
    need(abs(p["imbalance_db"]) <= 20, "imbalance_db must be within +-20 dB")
    need(p["sensor_bw_hz"] >= 0, "sensor_bw_hz must be >= 0 (0: unlimited)")
    need(60 <= p["truth_hz"] <= 4000, "truth_hz must be between 60 and 4000")
    need(p["speed"] > 0, "speed must be > 0")
    need(p["bvh_scale"] >= 0, "bvh_scale must be >= 0 (0: automatic)")
