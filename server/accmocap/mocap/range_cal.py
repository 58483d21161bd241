"""Range calibration, once in a sensor's life (DESIGN.md section 2, item 1).

The sensors are turned slowly through all orientations. On the still samples a calibrated sensor
reads |a| = 1 g, so we fit, per sensor, ``a_g = M (v - o)`` with M symmetric (scale and cross-axis
terms) and o the offset: an ellipsoid through the readings (the default). The paper's method,
per-axis min..max mapped to -1..1 after short peaks are suppressed, is kept as ``minmax``.
Both report their residual | |a| - 1 | on the still samples, and both refuse a sweep that did not
turn a sensor through enough orientations, since a fit on a patch of the sphere extrapolates.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import linalg, ndimage, optimize

from accmocap.errors import UserError
from accmocap.signal import SIGNAL

SMOOTH_WINDOW_S = 0.3  # s, median window that a usable sample's readings must agree with
SMOOTH_TOL_G = 0.015  # g (estimated), the most a usable sample may stray from that median
SHOCK_GUARD_S = 0.15  # s, also left out either side of a knock
PEAK_SUPPRESS_S = 0.2  # s, median filter that removes knocks before min..max
# Coverage: directions of the still samples, counted on a set of evenly spread directions.
COVERAGE_DIRECTIONS = 32
COVERAGE_ANGLE_DEG = 35.0  # a direction is covered if a still sample lies within this angle
MIN_COVERAGE = 0.6  # fraction of the directions that must be covered
MIN_STILL_SAMPLES = 60
METHODS = ("ellipsoid", "minmax")


@dataclass
class SensorRange:
    offset_fs: np.ndarray  # (3,) full-scale units, subtracted first
    matrix_g_per_fs: np.ndarray  # (3, 3) g per full-scale unit
    residual_mean_g: float  # mean | |a| - 1 | on still samples, g
    residual_max_g: float  # max | |a| - 1 | on still samples, g
    coverage: float  # fraction of directions the sweep reached (0..1)
    still_samples: int

    def apply(self, v: np.ndarray) -> np.ndarray:
        return (np.asarray(v, float) - self.offset_fs) @ self.matrix_g_per_fs.T

    def to_dict(self) -> dict[str, Any]:
        return {
            "offset_fs": [float(x) for x in self.offset_fs],
            "matrix_g_per_fs": [[float(x) for x in row] for row in self.matrix_g_per_fs],
            "residual_mean_g": float(self.residual_mean_g),
            "residual_max_g": float(self.residual_max_g),
            "coverage": float(self.coverage),
            "still_samples": int(self.still_samples),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SensorRange:
        try:
            offset = np.asarray(d["offset_fs"], float).reshape(3)
            matrix = np.asarray(d["matrix_g_per_fs"], float).reshape(3, 3)
        except (KeyError, ValueError, TypeError) as exc:
            raise UserError(
                f"a range calibration needs offset_fs (3 numbers) and matrix_g_per_fs (3x3): {exc}"
            ) from None
        return cls(
            offset,
            matrix,
            float(d.get("residual_mean_g", float("nan"))),
            float(d.get("residual_max_g", float("nan"))),
            float(d.get("coverage", float("nan"))),
            int(d.get("still_samples", 0)),
        )


@dataclass
class RangeCalibration:
    method: str
    sensors: list[SensorRange]
    source: dict[str, Any] = field(default_factory=dict)
    # the data channel's polarity of the sweep it was made from ("normal" or "inverted"): a
    # recording decoded with the other would come out mirrored (None: made before it was kept)
    data_polarity: str | None = None

    def check_polarity(self, data_polarity: str, where: str = "the range calibration") -> None:
        """A UserError when a recording's data polarity disagrees with the sweep's."""
        if self.data_polarity is not None and data_polarity != self.data_polarity:
            raise UserError(
                f"{where} was made from a sweep whose data channel was decoded as "
                f"{self.data_polarity}, this recording's as {data_polarity}: applying it would "
                "mirror every sensor; decode both with the same --board profile (or redo the "
                "range calibration on this setup)"
            )

    def apply(self, values: np.ndarray) -> np.ndarray:
        """(n, 15) full-scale values to g in the DESIGN.md convention."""
        values = np.asarray(values, float)
        out = np.empty_like(values)
        for s, cal in enumerate(self.sensors):
            out[:, 3 * s : 3 * s + 3] = cal.apply(values[:, 3 * s : 3 * s + 3])
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "version": 1,
            "method": self.method,
            "sensors": [dict(index=i, **s.to_dict()) for i, s in enumerate(self.sensors)],
            "source": self.source,
        } | ({"data_polarity": self.data_polarity} if self.data_polarity else {})

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RangeCalibration:
        if not isinstance(d, dict) or "sensors" not in d:
            raise UserError("not a range calibration: expected a JSON object with 'sensors'")
        sensors = [SensorRange.from_dict(s) for s in d["sensors"]]
        if len(sensors) != SIGNAL.sensors:
            raise UserError(
                f"the range calibration has {len(sensors)} sensors; the board has {SIGNAL.sensors}"
            )
        polarity = d.get("data_polarity")
        if polarity not in (None, "normal", "inverted"):
            raise UserError("a range calibration's data_polarity must be 'normal' or 'inverted'")
        return cls(str(d.get("method", "ellipsoid")), sensors, dict(d.get("source", {})), polarity)


def still_mask(v: np.ndarray, frame_hz: float, scale_fs: float) -> np.ndarray:
    """Frames free of shocks: each reading agrees with the median of its SMOOTH_WINDOW_S
    neighbourhood, and no knock is near.

    Turning a sensor by hand adds little linear acceleration (at 90 degrees per second and
    5 cm from the wrist, about 0.01 g), so a slow tumble is as good as holding still; what
    the ellipsoid must not see are the short peaks of knocks and jerks (the paper suppresses
    them too), which stand out from a running median.
    """
    win = max(3, round(SMOOTH_WINDOW_S * frame_hz) | 1)
    med = ndimage.median_filter(v, size=(win, 1), mode="nearest")
    bad = np.abs(v - med).max(axis=1) > SMOOTH_TOL_G * scale_fs
    guard = max(1, round(SHOCK_GUARD_S * frame_hz))
    bad = ndimage.binary_dilation(bad, iterations=guard)
    return ~bad


def _directions(n: int) -> np.ndarray:
    """n roughly evenly spread unit vectors (a Fibonacci sphere)."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    phi = np.pi * (1 + 5**0.5) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def coverage(a: np.ndarray) -> float:
    """Fraction of evenly spread directions with a reading within COVERAGE_ANGLE_DEG."""
    if a.shape[0] == 0:
        return 0.0
    u = a / np.linalg.norm(a, axis=1, keepdims=True)
    dirs = _directions(COVERAGE_DIRECTIONS)
    cos_min = np.cos(np.radians(COVERAGE_ANGLE_DEG))
    # subsample for speed: coverage does not need every frame
    step = max(1, u.shape[0] // 4000)
    hit = (u[::step] @ dirs.T).max(axis=0) >= cos_min
    return float(hit.mean())


def _fit_ellipsoid(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offset o and symmetric M with |M (v - o)| = 1: algebraic quadric fit, then geometric."""
    x, y, z = v.T
    design = np.column_stack([x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, x, y, z])
    coef, *_ = np.linalg.lstsq(design, np.ones(v.shape[0]), rcond=None)
    a, b, c, d, e, f, g, h, i = coef
    quad = np.array([[a, d, e], [d, b, f], [e, f, c]])
    lin = np.array([g, h, i])
    o = -0.5 * np.linalg.solve(quad, lin)
    # (v - o)^T quad (v - o) = 1 + o^T quad o; with the board's offsets (the zero-g level sits
    # well away from the reference) that constant may be negative, and quad with it
    k = 1.0 + o @ quad @ o
    shape = quad / k
    if np.any(np.linalg.eigvalsh(shape) <= 0):
        raise np.linalg.LinAlgError("not an ellipsoid")
    m = np.real(linalg.sqrtm(shape))
    m = 0.5 * (m + m.T)

    def pack(o_: np.ndarray, m_: np.ndarray) -> np.ndarray:
        return np.concatenate([o_, m_[np.triu_indices(3)]])

    def unpack(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m_ = np.zeros((3, 3))
        m_[np.triu_indices(3)] = p[3:]
        m_ = m_ + m_.T - np.diag(np.diag(m_))
        return p[:3], m_

    def residual(p: np.ndarray) -> np.ndarray:
        o_, m_ = unpack(p)
        return np.linalg.norm((v - o_) @ m_.T, axis=1) - 1.0

    sol = optimize.least_squares(residual, pack(o, m), loss="soft_l1", f_scale=0.02)
    return unpack(sol.x)


def _fit_minmax(v: np.ndarray, frame_hz: float) -> tuple[np.ndarray, np.ndarray]:
    win = max(3, round(PEAK_SUPPRESS_S * frame_hz) | 1)
    smooth = ndimage.median_filter(v, size=(win, 1), mode="nearest")
    lo, hi = smooth.min(axis=0), smooth.max(axis=0)
    o = 0.5 * (hi + lo)
    half = 0.5 * (hi - lo)
    if np.any(half <= 0):
        raise np.linalg.LinAlgError("an axis never moved")
    return o, np.diag(1.0 / half)


def calibrate_range_values(
    values: np.ndarray,
    frame_hz: float,
    method: str = "ellipsoid",
    usable: np.ndarray | None = None,
) -> RangeCalibration:
    """Range-calibrate all five sensors from (n, 15) decoded values of a sweep recording."""
    if method not in METHODS:
        raise UserError(
            f"unknown range-calibration method {method!r}: use one of {', '.join(METHODS)}"
        )
    values = np.asarray(values, float)
    if usable is None:
        usable = np.ones(values.shape[0], dtype=bool)
    sensors: list[SensorRange] = []
    for s in range(SIGNAL.sensors):
        label = f"sensor {s + 1}"
        v = values[:, 3 * s : 3 * s + 3]
        spread = np.percentile(v[usable], 99, axis=0) - np.percentile(v[usable], 1, axis=0)
        scale = float(np.median(spread) / 2) if v[usable].size else 0.0
        if not np.isfinite(scale) or scale <= 1e-6:
            raise UserError(
                f"{label} never moved in this recording: turn every sensor slowly through all "
                "orientations (upside down too) and record again"
            )
        still = still_mask(v, frame_hz, scale) & usable
        vs = v[still]
        if vs.shape[0] < MIN_STILL_SAMPLES:
            raise UserError(
                f"{label} was never still long enough ({vs.shape[0]} still frames, needs "
                f"{MIN_STILL_SAMPLES}): turn the sensors slowly, pausing now and then"
            )
        try:
            o, m = _fit_ellipsoid(vs)
        except (np.linalg.LinAlgError, ValueError):
            raise UserError(
                f"{label}'s readings do not lie on an ellipsoid: the sweep covered too few "
                "orientations; turn it slowly through all of them, upside down too"
            ) from None
        cov = coverage((vs - o) @ m.T)
        if cov < MIN_COVERAGE:
            raise UserError(
                f"{label} reached only {cov:.0%} of orientations (needs {MIN_COVERAGE:.0%}): "
                "turn it slowly through all orientations, upside down and on every side, "
                "and record the sweep again"
            )
        if method == "minmax":
            try:
                o, m = _fit_minmax(v[usable], frame_hz)
            except np.linalg.LinAlgError:
                raise UserError(f"{label} has an axis that never moved: sweep again") from None
        res = np.abs(np.linalg.norm((vs - o) @ m.T, axis=1) - 1.0)
        sensors.append(
            SensorRange(o, m, float(res.mean()), float(res.max()), cov, int(vs.shape[0]))
        )
    return RangeCalibration(method, sensors)


def calibrate_range(result: Any, method: str = "ellipsoid") -> RangeCalibration:
    """Range-calibrate from a decoded sweep (a DecodeResult of uncalibrated values)."""
    from accmocap.signal import FLAG_CLIPPED, FLAG_NOT_LOCKED

    t = np.asarray(result.t_s)
    frame_hz = float(1.0 / np.median(np.diff(t))) if t.size > 1 else SIGNAL.nominal_cycle_hz
    bad = FLAG_CLIPPED | FLAG_NOT_LOCKED
    usable = (np.asarray(result.flags) & bad) == 0
    cal = calibrate_range_values(result.values, frame_hz, method, usable)
    cal.data_polarity = result.report.get("data_polarity")
    cal.source = {
        "frames": int(t.size),
        "duration_s": float(result.report.get("duration_s", 0.0)),
        "sample_rate_hz": result.report.get("sample_rate_hz"),
    }
    return cal
