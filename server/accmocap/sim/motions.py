"""What the five sensors feel: specific force in each sensor's frame, in g (the truth).

Sign convention (DESIGN.md section 2): a static sensor reads the direction of gravity in its own
frame, +1 on an axis pointing straight down; with motion it reads
``R_sensor<-global . (g_hat - p''/g)``, g_hat = (0, 0, -1), global z up.

Every motion answers ``specific_force_g(t_s) -> (n, 5, 3)`` for any times (also negative ones,
for the card's pre-roll: it holds its first pose there) and lists its ``segments``
(``{"kind": "still"|"moving"|"knock", "t0_s", "t1_s", ...}``) for the sidecar JSON.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from accmocap.errors import UserError
from accmocap.signal import SIGNAL
from accmocap.sim import randomness
from accmocap.sim.rotations import (
    G_HAT_GLOBAL,
    G_MPS2,
    random_rotations,
    random_unit_vectors,
    rot_x,
    rot_y,
    slerp_unit,
    smoothstep,
)

N_SENSORS = SIGNAL.sensors
FD_STEP_S = 1e-3  # central-difference step for p'' of analytic and spline trajectories


class Motion:
    name = "motion"

    def __init__(self) -> None:
        self.segments: list[dict[str, Any]] = []
        self.info: dict[str, Any] = {}

    def specific_force_g(self, t_s: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class KinematicMotion(Motion):
    """A motion given by each sensor's pose; p'' comes from central differences."""

    def sensor_pose(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R_global_from_sensor (n, 5, 3, 3), position_m (n, 5, 3))."""
        raise NotImplementedError

    def specific_force_g(self, t_s: np.ndarray) -> np.ndarray:
        t_s = np.asarray(t_s, dtype=float)
        h = FD_STEP_S
        R_global_from_sensor, p = self.sensor_pose(t_s)
        _, p_minus = self.sensor_pose(t_s - h)
        _, p_plus = self.sensor_pose(t_s + h)
        p_dd = (p_plus - 2.0 * p + p_minus) / (h * h)
        f_global = G_HAT_GLOBAL - p_dd / G_MPS2
        # R_sensor<-global is the transpose of R_global<-sensor
        return np.einsum("nsji,nsj->nsi", R_global_from_sensor, f_global)


# ---------------------------------------------------------------------------------------------
# Held poses with smooth transitions (static, calibration)


class PoseSchedule:
    """Unit gravity vectors per sensor, held then slerped to the next (quintic ease)."""

    def __init__(self, hold_start: np.ndarray, hold_end: np.ndarray, poses: np.ndarray):
        self.hold_start = hold_start  # s
        self.hold_end = hold_end  # s
        self.poses = poses  # (m, 5, 3) unit vectors in the sensor frame

    def evaluate(self, t_s: np.ndarray) -> np.ndarray:
        t_s = np.asarray(t_s, dtype=float)
        m = len(self.hold_start)
        i = np.clip(np.searchsorted(self.hold_start, t_s, side="right") - 1, 0, m - 1)
        j = np.minimum(i + 1, m - 1)
        span = np.maximum(self.hold_start[j] - self.hold_end[i], 1e-9)
        u = np.where(j > i, (t_s - self.hold_end[i]) / span, 0.0)
        s = smoothstep(u)
        return slerp_unit(self.poses[i], self.poses[j], np.repeat(s[:, None], N_SENSORS, 1))

    def segments(self, duration_s: float, labels: list[dict[str, Any]] | None = None) -> list:
        out = []
        m = len(self.hold_start)
        for k in range(m):
            t0, t1 = max(self.hold_start[k], 0.0), min(self.hold_end[k], duration_s)
            if t1 > t0:
                seg = {"kind": "still", "t0_s": round(float(t0), 6), "t1_s": round(float(t1), 6)}
                if labels:
                    seg.update(labels[k])
                out.append(seg)
            if k + 1 < m:
                t0, t1 = max(self.hold_end[k], 0.0), min(self.hold_start[k + 1], duration_s)
                if t1 > t0:
                    out.append(
                        {"kind": "moving", "t0_s": round(float(t0), 6), "t1_s": round(float(t1), 6)}
                    )
        return out


def _hold_times(
    rng: np.random.Generator, duration_s: float, holds_s: list[float] | None, move_s: tuple
) -> tuple[np.ndarray, np.ndarray]:
    """Hold intervals from t <= 0 to past the end; random lengths unless holds_s is given."""
    starts, ends = [], []
    t = -0.5  # the first hold covers the pre-roll and the first half second
    k = 0
    while t < duration_s + 1.0:
        hold = holds_s[k % len(holds_s)] if holds_s else rng.uniform(1.0, 3.0)
        starts.append(t)
        ends.append(t + hold + (0.5 if k == 0 else 0.0))
        t = ends[-1] + rng.uniform(*move_s)
        k += 1
    starts[0] = -1e9
    return np.array(starts), np.array(ends)


class StaticMotion(Motion):
    """Random held poses: a uniform random orientation per sensor, held 1-3 s, smooth moves.

    The sensors are turned about their own centre, so there is no linear acceleration: the
    truth has |a| = 1 at every instant, also during the transitions.
    """

    name = "static"

    def __init__(self, duration_s: float, seed: int):
        super().__init__()
        rng = randomness.generator(seed, randomness.STREAM_MOTION)
        starts, ends = _hold_times(rng, duration_s, None, (0.3, 0.6))
        poses = random_unit_vectors(rng, (len(starts), N_SENSORS))
        self.schedule = PoseSchedule(starts, ends, poses)
        self.segments = self.schedule.segments(duration_s)

    def specific_force_g(self, t_s: np.ndarray) -> np.ndarray:
        return self.schedule.evaluate(t_s)


class StillMotion(Motion):
    """One random held pose for the whole take: nothing moves (the hardest case for finding the
    cycle's start edge, DESIGN.md section 1, since the reference is then not the only constant)."""

    name = "still"

    def __init__(self, duration_s: float, seed: int):
        super().__init__()
        rng = randomness.generator(seed, randomness.STREAM_MOTION)
        poses = random_unit_vectors(rng, (1, N_SENSORS))
        self.schedule = PoseSchedule(np.array([-1e9]), np.array([1e9]), poses)
        self.segments = self.schedule.segments(duration_s)

    def specific_force_g(self, t_s: np.ndarray) -> np.ndarray:
        return self.schedule.evaluate(t_s)


class CalibrationMotion(Motion):
    """The mounting-calibration session of DESIGN.md section 2 on two arms.

    Sensors: right upper arm, right forearm, right hand, left upper arm, left forearm, each
    mounted with a fixed random rotation (``R_limb_from_sensor``, in the sidecar). The actor
    stands arms down, holds pose H (limbs horizontal, limb z up: gravity (0, 0, -1) in the limb
    frame) then pose V (bones pointing down: gravity (1, 0, 0)), then a few other poses, and
    repeats. Limbs turn about their own sensor, so there is no linear acceleration.
    """

    name = "calibration"
    BONES = ("right_upper_arm", "right_forearm", "right_hand", "left_upper_arm", "left_forearm")
    G_LIMB_H = np.array([0.0, 0.0, -1.0])
    G_LIMB_V = np.array([1.0, 0.0, 0.0])

    def __init__(self, duration_s: float, seed: int):
        super().__init__()
        rng = randomness.generator(seed, randomness.STREAM_MOTION)
        R_limb_from_sensor = random_rotations(rng, N_SENSORS)
        # one round: rest (V), H, V, three other poses; then again
        round_holds = [2.0, 4.0, 4.0, 2.0, 2.0, 2.0]
        round_kinds = ["V", "H", "V", "other", "other", "other"]
        starts, ends = _hold_times(rng, duration_s, round_holds, (0.8, 1.2))
        g_limb = np.empty((len(starts), N_SENSORS, 3))
        labels = []
        for k in range(len(starts)):
            kind = round_kinds[k % len(round_kinds)]
            labels.append({"pose": kind})
            if kind == "H":
                g_limb[k] = self.G_LIMB_H
            elif kind == "V":
                g_limb[k] = self.G_LIMB_V
            else:
                g_limb[k] = random_unit_vectors(rng, (N_SENSORS,))
        # sensor reads R_sensor<-limb . g_limb
        poses = np.einsum("sji,ksj->ksi", R_limb_from_sensor, g_limb)
        self.schedule = PoseSchedule(starts, ends, poses)
        self.segments = self.schedule.segments(duration_s, labels)
        self.info = {
            "bones": list(self.BONES),
            "R_limb_from_sensor": np.round(R_limb_from_sensor, 12).tolist(),
            "g_limb_pose_H": self.G_LIMB_H.tolist(),
            "g_limb_pose_V": self.G_LIMB_V.tolist(),
        }

    def specific_force_g(self, t_s: np.ndarray) -> np.ndarray:
        return self.schedule.evaluate(t_s)


# ---------------------------------------------------------------------------------------------
# Sweep: the range-calibration recording


class SweepMotion(Motion):
    """Every sensor tumbles through all orientations, with pauses and a few sharp knocks.

    Gravity in the sensor frame follows a spherical spiral (pole to pole in 30 s, one turn
    every 4 s), rotated by a random rotation per sensor; the path pauses 1.5 s every 10 s.
    Knocks are 0.1 s Hann pulses of 1-3 g in a random direction, one sensor at a time.
    """

    name = "sweep"
    POLE_TO_POLE_S = 30.0
    TURN_S = 4.0
    PAUSE_EVERY_S = 10.0
    PAUSE_S = 1.5
    KNOCK_S = 0.1

    def __init__(self, duration_s: float, seed: int):
        super().__init__()
        rng = randomness.generator(seed, randomness.STREAM_MOTION)
        self.Q = random_rotations(rng, N_SENSORS)
        self.phase = rng.uniform(0, 2 * np.pi, N_SENSORS)
        # path parameter u(t): advances at 1 s/s except in pauses (smooth ramps of 0.3 s)
        grid_dt = 0.01
        self.grid_t = np.arange(-3.0, duration_s + 3.0, grid_dt)
        pause_starts = np.arange(self.PAUSE_EVERY_S - self.PAUSE_S, duration_s, self.PAUSE_EVERY_S)
        rate = np.ones_like(self.grid_t)
        ramp = 0.3
        for p0 in pause_starts:
            p1 = p0 + self.PAUSE_S
            down = smoothstep((self.grid_t - (p0 - ramp)) / ramp)
            up = smoothstep((self.grid_t - p1) / ramp)
            rate *= 1.0 - down * (1.0 - up)
        self.grid_u = np.concatenate([[0.0], np.cumsum(rate[:-1]) * grid_dt])
        self.grid_u -= np.interp(0.0, self.grid_t, self.grid_u)
        # knocks: away from pauses
        n_knocks = max(3, int(duration_s / 12))
        knocks = []
        tries = 0
        while len(knocks) < n_knocks and tries < 1000:
            tries += 1
            t0 = rng.uniform(0.5, max(duration_s - 0.5, 0.6))
            in_pause = any(
                p0 - ramp - 0.2 < t0 < p0 + self.PAUSE_S + ramp + 0.2 for p0 in pause_starts
            )
            if in_pause or any(abs(t0 - k["t0_s"]) < 0.5 for k in knocks):
                continue
            knocks.append(
                {
                    "kind": "knock",
                    "t0_s": round(float(t0), 6),
                    "t1_s": round(float(t0 + self.KNOCK_S), 6),
                    "sensor": int(rng.integers(N_SENSORS)),
                    "peak_g": round(float(rng.uniform(1.0, 3.0)), 6),
                    "direction": np.round(random_unit_vectors(rng, ()), 12).tolist(),
                }
            )
        knocks.sort(key=lambda k: k["t0_s"])
        self.knocks = knocks
        segs: list[dict[str, Any]] = []
        for p0 in pause_starts:
            segs.append(
                {
                    "kind": "still",
                    "t0_s": round(float(p0), 6),
                    "t1_s": round(float(p0 + self.PAUSE_S), 6),
                }
            )
        self.segments = sorted(segs + knocks, key=lambda s: s["t0_s"])
        self.info = {"pole_to_pole_s": self.POLE_TO_POLE_S, "turn_s": self.TURN_S}

    def specific_force_g(self, t_s: np.ndarray) -> np.ndarray:
        t_s = np.asarray(t_s, dtype=float)
        u = np.interp(t_s, self.grid_t, self.grid_u)
        theta = np.pi * (0.5 - 0.5 * np.cos(np.pi * u / self.POLE_TO_POLE_S))
        phi = 2 * np.pi * u[:, None] / self.TURN_S + self.phase[None, :]
        st = np.sin(theta)[:, None]
        d = np.stack(
            [st * np.cos(phi), st * np.sin(phi), np.repeat(np.cos(theta)[:, None], N_SENSORS, 1)],
            -1,
        )
        out = np.einsum("sij,nsj->nsi", self.Q, d)
        for k in self.knocks:
            inside = (t_s >= k["t0_s"]) & (t_s < k["t1_s"])
            if not inside.any():
                continue
            x = (t_s[inside] - k["t0_s"]) / self.KNOCK_S
            pulse = k["peak_g"] * np.sin(np.pi * x) ** 2
            out[inside, k["sensor"]] += pulse[:, None] * np.asarray(k["direction"])[None, :]
        return out


# ---------------------------------------------------------------------------------------------
# Wave: a scripted arm wave with real kinematics


class WaveMotion(KinematicMotion):
    """Torso, right upper arm, right forearm, right hand, left upper arm; the right arm waves.

    The actor faces +x, right is -y. Every 8 s: rest 1.5 s, raise the right arm sideways (1 s),
    wave the forearm at 1.5 Hz (4 s), lower it (1 s), rest. The torso sways +-4 deg at 0.3 Hz;
    the left arm swings gently. Sensors sit mid-bone; p'' is the real second derivative.
    """

    name = "wave"
    BONES = ("torso", "right_upper_arm", "right_forearm", "right_hand", "left_upper_arm")
    LENGTH_M = (0.5, 0.3, 0.27, 0.09, 0.3)
    PELVIS_M = np.array([0.0, 0.0, 1.0])
    SHOULDER_HALF_M = 0.18
    PERIOD_S = 8.0

    # limb frames with the limb horizontal, limb z up (pose H); columns are the limb axes
    _R_RIGHT_H = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    _R_LEFT_H = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    _R_TORSO = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])

    def __init__(self, duration_s: float, seed: int):
        super().__init__()
        rng = randomness.generator(seed, randomness.STREAM_MOTION)
        self.R_limb_from_sensor = random_rotations(rng, N_SENSORS)
        self.info = {
            "bones": list(self.BONES),
            "bone_length_m": list(self.LENGTH_M),
            "R_limb_from_sensor": np.round(self.R_limb_from_sensor, 12).tolist(),
        }
        segs = []
        for c0 in np.arange(0.0, duration_s, self.PERIOD_S):
            for a, b, kind in ((0.0, 1.5, "still"), (1.5, 7.5, "moving"), (7.5, 8.0, "still")):
                t0, t1 = c0 + a, min(c0 + b, duration_s)
                if t1 > t0:
                    segs.append(
                        {"kind": kind, "t0_s": round(float(t0), 6), "t1_s": round(float(t1), 6)}
                    )
        # the torso sways and the left arm swings all the time: only the right arm is still
        for s in segs:
            if s["kind"] == "still":
                s["kind"] = "right_arm_still"
        self.segments = segs

    def limb_pose(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R_global_from_limb (n, 5, 3, 3), joint position (n, 5, 3))."""
        t = np.asarray(t_s, dtype=float)
        tau = np.mod(t, self.PERIOD_S)
        raise_ = smoothstep((tau - 1.5) / 1.0) * (1.0 - smoothstep((tau - 6.5) / 1.0))
        wave_env = smoothstep((tau - 2.3) / 0.5) * (1.0 - smoothstep((tau - 6.3) / 0.4))
        w = 2 * np.pi * 1.5 * t
        sway = rot_x(np.radians(4.0) * np.sin(2 * np.pi * 0.3 * t)) @ rot_y(
            np.radians(2.0) * np.sin(2 * np.pi * 0.21 * t)
        )
        R_torso = sway @ self._R_TORSO
        abduct = np.radians(95.0) * raise_  # 0: arm down, 90 deg: horizontal
        R_upper = sway @ rot_x(np.radians(90.0) - abduct) @ self._R_RIGHT_H
        elbow = raise_ * (np.radians(90.0) + wave_env * np.radians(30.0) * np.sin(w))
        R_fore = R_upper @ rot_y(-elbow)
        wrist = wave_env * np.radians(20.0) * np.sin(w + 0.6)
        R_hand = R_fore @ rot_y(-wrist)
        swing = np.radians(8.0) + np.radians(5.0) * np.sin(2 * np.pi * 0.5 * t)
        R_left = sway @ rot_x(-(np.radians(90.0) - swing)) @ self._R_LEFT_H
        R = np.stack([R_torso, R_upper, R_fore, R_hand, R_left], axis=1)
        x_of = R[..., :, 0]  # each bone's direction (limb x) in the global frame
        L = self.LENGTH_M
        pelvis = np.broadcast_to(self.PELVIS_M, t.shape + (3,))
        neck = pelvis + L[0] * x_of[:, 0]
        side = sway[..., :, 1]  # the torso's left (+y) in the global frame
        r_shoulder = neck - self.SHOULDER_HALF_M * side
        l_shoulder = neck + self.SHOULDER_HALF_M * side
        r_elbow = r_shoulder + L[1] * x_of[:, 1]
        r_wrist = r_elbow + L[2] * x_of[:, 2]
        joints = np.stack([pelvis, r_shoulder, r_elbow, r_wrist, l_shoulder], axis=1)
        return R, joints

    def sensor_pose(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        R_global_from_limb, joints = self.limb_pose(t_s)
        half = 0.5 * np.asarray(self.LENGTH_M)[None, :, None]
        p = joints + half * R_global_from_limb[..., :, 0]
        R_global_from_sensor = R_global_from_limb @ self.R_limb_from_sensor[None]
        return R_global_from_sensor, p


def make_motion(spec: str, duration_s: float, seed: int, params: dict[str, Any]) -> Motion:
    """``static | still | sweep | calibration | wave | bvh:PATH`` -> a Motion."""
    if spec == "static":
        return StaticMotion(duration_s, seed)
    if spec == "still":
        return StillMotion(duration_s, seed)
    if spec == "sweep":
        return SweepMotion(duration_s, seed)
    if spec == "calibration":
        return CalibrationMotion(duration_s, seed)
    if spec == "wave":
        return WaveMotion(duration_s, seed)
    if spec.startswith("bvh:"):
        from accmocap.sim.bvh import BvhMotion

        return BvhMotion(spec[4:], duration_s, seed, params)
    raise UserError(
        f"unknown motion {spec!r}; choose static, still, sweep, calibration, wave or bvh:PATH.bvh"
    )
