"""Mounting calibration, once per session (DESIGN.md section 2, item 2).

The actor holds each limb in two known poses; a still sensor reads gravity in its own frame, so
the two readings a (pose H) and b (pose V) and the directions gravity is expected to have in the
limb frame in those poses (expect_a, expect_b) fix the rotation R_limb_from_sensor: the
two-vector (TRIAD) problem. With the defaults (pose H: limb z up, gravity (0, 0, -1); pose V:
bone down, gravity (1, 0, 0)) and a perpendicular to b this is exactly
``R_limb_from_sensor = [b, -a x b, -a]^T``.

Measured a and b are never exactly perpendicular. Rather than trusting one of them fully (the
classic TRIAD), both pairs are made perpendicular symmetrically about their bisector, so the
error is shared evenly; the angle between a and b before that is the first quality figure.

TypeScript twin: web/src/mocap/mounting.ts; both are held to shared/vectors/mocap.limb_from_sensor.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from accmocap.errors import UserError

POSE_H_GRAVITY_LIMB = (0.0, 0.0, -1.0)  # pose H: limb horizontal, limb z up
POSE_V_GRAVITY_LIMB = (1.0, 0.0, 0.0)  # pose V: bone pointing down
# Quality limits: a pose is asked for again beyond these.
MAX_ANGLE_ERROR_DEG = 10.0  # degrees, |angle(a, b) - angle(expect_a, expect_b)|
MAX_POSE_STD_G = 0.03  # g, the most a held pose's readings may wander
MAX_MAGNITUDE_ERROR_G = 0.1  # g, | |a| - 1 | of a held pose's mean


def _unit(v: NDArray[np.float64], what: str) -> NDArray[np.float64]:
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n == 0.0:
        raise UserError(f"{what} has no direction (a zero reading): is the sensor connected?")
    return v / n


def _pair_frame(u: NDArray[np.float64], v: NDArray[np.float64], what: str) -> NDArray[np.float64]:
    """Orthonormal frame (columns) from two directions, symmetric in them: the bisector, the
    half-difference and their cross product."""
    u = _unit(u, what)
    v = _unit(v, what)
    m = u + v
    d = u - v
    if np.linalg.norm(m) < 1e-9 or np.linalg.norm(d) < 1e-9:
        raise UserError(
            f"{what}: the two poses read the same (or opposite) direction; hold the limb "
            "horizontal for the first pose and vertical for the second"
        )
    m = m / np.linalg.norm(m)
    d = d - (d @ m) * m
    d = d / np.linalg.norm(d)
    return np.column_stack([m, d, np.cross(m, d)])


def limb_from_sensor(
    a: ArrayLike,
    b: ArrayLike,
    expect_a: ArrayLike = POSE_H_GRAVITY_LIMB,
    expect_b: ArrayLike = POSE_V_GRAVITY_LIMB,
) -> NDArray[np.float64]:
    """R_limb_from_sensor (3x3) from the readings a, b of two poses (any unit) and the gravity
    directions expected in the limb frame in those poses. It takes a to expect_a and b to
    expect_b (exactly, when the angle between a and b is the expected one)."""
    a = np.asarray(a, dtype=np.float64).reshape(3)
    b = np.asarray(b, dtype=np.float64).reshape(3)
    ea = np.asarray(expect_a, dtype=np.float64).reshape(3)
    eb = np.asarray(expect_b, dtype=np.float64).reshape(3)
    S = _pair_frame(a, b, "the sensor's readings")
    L = _pair_frame(ea, eb, "the expected gravity directions")
    return L @ S.T


def angle_deg(u: ArrayLike, v: ArrayLike) -> float:
    """Angle between two vectors in degrees (atan2 form: accurate near 0 and 180)."""
    u = np.asarray(u, dtype=np.float64).reshape(3)
    v = np.asarray(v, dtype=np.float64).reshape(3)
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v)), u @ v)))


@dataclass
class PoseStats:
    mean: NDArray[np.float64]  # (3,) mean reading, g
    std_g: float  # largest per-axis standard deviation over the pose, g
    magnitude_error_g: float  # | |mean| - 1 |, g
    samples: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "mean": [float(x) for x in self.mean],
            "std_g": float(self.std_g),
            "magnitude_error_g": float(self.magnitude_error_g),
            "samples": int(self.samples),
        }


def pose_stats(samples: ArrayLike) -> PoseStats:
    """Mean, stillness and magnitude of one held pose's readings (n, 3), in g."""
    s = np.asarray(samples, dtype=np.float64).reshape(-1, 3)
    if s.shape[0] == 0:
        raise UserError("a pose needs at least one frame: hold it still for a second")
    mean = s.mean(axis=0)
    std = float(s.std(axis=0).max()) if s.shape[0] > 1 else 0.0
    return PoseStats(mean, std, abs(float(np.linalg.norm(mean)) - 1.0), int(s.shape[0]))


@dataclass
class MountingCalibration:
    R_limb_from_sensor: NDArray[np.float64]  # (3, 3)
    angle_ab_deg: float  # angle between the two readings before they were made perpendicular
    angle_error_deg: float  # |angle_ab - angle(expect_a, expect_b)|
    pose_a: PoseStats
    pose_b: PoseStats
    expect_a: tuple[float, float, float]
    expect_b: tuple[float, float, float]

    @property
    def problems(self) -> list[str]:
        """What is wrong with the calibration, for a person; empty when it is good."""
        out = []
        if self.angle_error_deg > MAX_ANGLE_ERROR_DEG:
            out.append(
                f"the two poses are {self.angle_ab_deg:.0f} degrees apart, not "
                f"{self.angle_ab_deg - self.angle_error_deg:.0f}: hold them again, more exactly"
            )
        for name, p in (("first", self.pose_a), ("second", self.pose_b)):
            if p.std_g > MAX_POSE_STD_G:
                out.append(f"the {name} pose was not still ({p.std_g:.3f} g): hold it again")
            if p.magnitude_error_g > MAX_MAGNITUDE_ERROR_G:
                out.append(
                    f"the {name} pose reads {p.magnitude_error_g:.2f} g off 1 g: "
                    "is the sensor range-calibrated?"
                )
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "R_limb_from_sensor": [[float(x) for x in row] for row in self.R_limb_from_sensor],
            "angle_ab_deg": float(self.angle_ab_deg),
            "angle_error_deg": float(self.angle_error_deg),
            "pose_a": self.pose_a.to_dict(),
            "pose_b": self.pose_b.to_dict(),
            "expect_a": list(self.expect_a),
            "expect_b": list(self.expect_b),
            "problems": self.problems,
        }


def mounting_calibration(
    samples_a: ArrayLike,
    samples_b: ArrayLike,
    expect_a: ArrayLike = POSE_H_GRAVITY_LIMB,
    expect_b: ArrayLike = POSE_V_GRAVITY_LIMB,
) -> MountingCalibration:
    """The mounting calibration of one sensor from the frames (n, 3) of its two held poses."""
    pa = pose_stats(samples_a)
    pb = pose_stats(samples_b)
    ea = tuple(float(x) for x in np.asarray(expect_a, dtype=np.float64).reshape(3))
    eb = tuple(float(x) for x in np.asarray(expect_b, dtype=np.float64).reshape(3))
    R = limb_from_sensor(pa.mean, pb.mean, ea, eb)
    ab = angle_deg(pa.mean, pb.mean)
    return MountingCalibration(R, ab, abs(ab - angle_deg(ea, eb)), pa, pb, ea, eb)  # type: ignore[arg-type]


# -- a calibration against its prompt -------------------------------------------------------
# Two still poses fix R_limb_from_sensor whatever the actor really did: a torso held like a
# hanging arm for "Stand upright" calibrates green and comes out upside down (issue 12). What
# gives it away is the take: a torso or pelvis stands upright in almost every frame an actor
# records, so a calibration under which it points downward in most frames is refused.
HANGING_BELOW_DEG = 30.0  # degrees below the horizontal: the bone reads as hanging
MAX_HANGING_FRACTION = 0.5  # of the frames, for a bone whose pose V is upright


def prompted_upright(expect_b: ArrayLike) -> bool:
    """Whether pose V stands the bone upright (gravity along -x in the limb frame)."""
    return float(np.asarray(expect_b, dtype=np.float64).reshape(3)[0]) < -0.5


def hanging_fraction(R_limb_from_sensor: ArrayLike, a_g: ArrayLike) -> float:
    """The fraction of frames (n, 3), in g, in which the bone under this calibration points
    more than HANGING_BELOW_DEG below the horizontal (gravity along +x in the limb frame)."""
    R = np.asarray(R_limb_from_sensor, dtype=np.float64).reshape(3, 3)
    a = np.asarray(a_g, dtype=np.float64).reshape(-1, 3)
    n = np.linalg.norm(a, axis=1)
    ok = n > 0
    if not ok.any():
        return 0.0
    x = (a[ok] @ R[0]) / n[ok]  # the limb-x component of gravity's direction
    return float(np.mean(x > np.sin(np.radians(HANGING_BELOW_DEG))))


def hanging_problem(bone: str, expect_b: ArrayLike, fraction: float) -> str | None:
    """The sentence refusing a calibration whose upright bone reads as hanging, or None."""
    if not prompted_upright(expect_b) or fraction <= MAX_HANGING_FRACTION:
        return None
    label = bone.replace("_", " ")
    return (
        f"the {label} reads as hanging in {fraction * 100:.0f} % of the take: stand upright "
        "for this pose and calibrate it again"
    )
