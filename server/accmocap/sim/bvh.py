"""Sensors driven by a BVH motion-capture file: forward kinematics at five bones.

- BVH is Y-up; ours is z-up (DESIGN.md section 2): (x, y, z)_bvh -> (x, -z, y).
- Units differ between files (CMU cgspeed is not metres): scaled so the rest pose stands
  1.7 m tall, unless ``bvh_scale`` (metres per file unit) is set.
- Each sensor sits mid-bone (half the bone's longest child offset, in the joint's frame), with
  a fixed random mounting rotation ``R_limb_from_sensor``; the limb frame has x along the bone
  towards the child (DESIGN.md section 2).
- p'' comes from the sensor's trajectory low-passed at ``bvh_smooth_hz`` (zero phase, in the
  motion's own time: mocap marker noise would otherwise dominate a second derivative), then a
  natural cubic spline, then central differences.
- ``speed`` plays the file slowed down (0.25: four times slower; accelerations scale by
  speed^2). The file plays once and then HOLDS its last frame (looping would jump): it holds
  frame 0 before t = 0, eases in over the first RAMP_S (so motion time lags real time by
  RAMP_S / 2), eases out at the end the same way, then holds; no velocity jumps, so no
  spurious spikes in p''.
- A leading all-zero frame (a rest pose some exporters prepend) is dropped.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from accmocap.errors import UserError
from accmocap.sim import randomness
from accmocap.sim.motions import N_SENSORS, KinematicMotion
from accmocap.sim.rotations import random_rotations

STANDING_HEIGHT_M = 1.7
RAMP_S = 1.0  # ease-in and ease-out of the playback, real seconds
# BVH (x, y, z), y up  ->  ours (x, -z, y), z up
R_GLOBAL_FROM_BVH = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

# Default bones, by role; the first name found (case-insensitive) is used.
DEFAULT_BONE_CANDIDATES = (
    ("chest", "spine", "spine1", "spine2", "upperchest", "abdomen", "torso"),
    ("rshldr", "rightarm", "rightupperarm", "r_upperarm", "rupperarm", "rarm"),
    ("rforearm", "rightforearm", "r_forearm", "rlowerarm", "rightlowerarm"),
    ("lshldr", "leftarm", "leftupperarm", "l_upperarm", "lupperarm", "larm"),
    ("lforearm", "leftforearm", "l_forearm", "llowerarm", "leftlowerarm"),
)


@dataclass
class Joint:
    name: str
    parent: int  # -1 for the root
    offset: np.ndarray  # file units, in the parent's frame
    channels: list[str] = field(default_factory=list)
    children: list[int] = field(default_factory=list)
    end_sites: list[np.ndarray] = field(default_factory=list)
    channel_start: int = 0


@dataclass
class Bvh:
    joints: list[Joint]
    frames: np.ndarray  # (F, channels)
    frame_time_s: float


def parse_bvh(path: str | Path) -> Bvh:
    try:
        text = Path(path).read_text(errors="replace")
    except OSError as exc:
        raise UserError(f"cannot read BVH file {path}: {exc.strerror}") from None
    head, sep, motion = text.partition("MOTION")
    if not sep:
        raise UserError(f"{path} is not a BVH file (no MOTION section)")
    tokens = head.split()
    joints: list[Joint] = []
    stack: list[int] = []
    n_channels = 0
    i = 0
    pending_end = False
    try:
        while i < len(tokens):
            tok = tokens[i]
            if tok in ("ROOT", "JOINT"):
                parent = stack[-1] if stack else -1
                joints.append(Joint(tokens[i + 1], parent, np.zeros(3)))
                if parent >= 0:
                    joints[parent].children.append(len(joints) - 1)
                i += 2
            elif tok == "End":
                pending_end = True
                i += 2
            elif tok == "{":
                stack.append(-2 if pending_end else len(joints) - 1)
                if pending_end:
                    stack[-1] = -2
                i += 1
            elif tok == "}":
                stack.pop()
                pending_end = False
                i += 1
            elif tok == "OFFSET":
                off = np.array([float(x) for x in tokens[i + 1 : i + 4]])
                if pending_end:
                    owner = next(s for s in reversed(stack) if s >= 0)
                    joints[owner].end_sites.append(off)
                else:
                    joints[stack[-1]].offset = off
                i += 4
            elif tok == "CHANNELS":
                count = int(tokens[i + 1])
                j = joints[stack[-1]]
                j.channels = tokens[i + 2 : i + 2 + count]
                j.channel_start = n_channels
                n_channels += count
                i += 2 + count
            else:
                i += 1
        # the stack for End Site braces pushes -2; fix parents popped above
        lines = motion.strip().splitlines()
        n_frames = int(lines[0].split(":")[1])
        frame_time = float(lines[1].split(":")[1])
        # the whole block at once: twenty times faster than a float() per value on the long
        # clips retiming reads (a 25-minute slowed animation has 45000 frames); a bad token
        # ends the parse early (with a warning), which the size check below reports
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            values = np.fromstring(" ".join(lines[2 : 2 + n_frames]), dtype=float, sep=" ")
        if n_frames == 0 or values.size != n_frames * n_channels:
            raise ValueError
        frames = values.reshape(n_frames, n_channels)
    except (IndexError, ValueError, StopIteration):
        raise UserError(
            f"{path}: cannot parse this BVH file (malformed HIERARCHY or MOTION)"
        ) from None
    if frames.ndim != 2 or frames.shape[1] != n_channels or len(frames) < 2:
        raise UserError(f"{path}: the MOTION rows do not match the {n_channels} channels declared")
    if len(frames) > 2 and not frames[0].any() and frames[1].any():
        frames = frames[1:]
    return Bvh(joints, frames, frame_time)


def euler_matrices(axes: str, angles_deg: np.ndarray) -> np.ndarray:
    """Rotation matrices (F, 3, 3) of intrinsic rotations about ``axes`` (e.g. "ZXY") in order:
    R = R_first @ R_second @ ...; what Rotation.from_euler(axes, degrees=True).as_matrix()
    gives (to 1e-15), without its quaternions: a third of the time."""
    a = np.deg2rad(np.asarray(angles_deg, dtype=float)).reshape(len(angles_deg), -1)
    out: np.ndarray | None = None
    for k, axis in enumerate(axes.upper()):
        c, s = np.cos(a[:, k]), np.sin(a[:, k])
        m = np.zeros((len(a), 3, 3))
        i = "XYZ".index(axis)
        j, k2 = (i + 1) % 3, (i + 2) % 3
        m[:, i, i] = 1.0
        m[:, j, j] = c
        m[:, k2, k2] = c
        m[:, j, k2] = -s
        m[:, k2, j] = s
        out = m if out is None else out @ m
    assert out is not None
    return out


def forward_kinematics(bvh: Bvh, frames: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Global rotations (F, J, 3, 3) and joint positions (F, J, 3), BVH frame and units."""
    frames = bvh.frames if frames is None else frames
    F, J = len(frames), len(bvh.joints)
    R = np.empty((F, J, 3, 3))
    p = np.empty((F, J, 3))
    for j, joint in enumerate(bvh.joints):
        rot_names = [c for c in joint.channels if c.lower().endswith("rotation")]
        pos_names = [c for c in joint.channels if c.lower().endswith("position")]
        if rot_names:
            cols = [joint.channel_start + joint.channels.index(c) for c in rot_names]
            axes = "".join(c[0].upper() for c in rot_names)  # intrinsic, in listed order
            R_local = euler_matrices(axes, frames[:, cols])
        else:
            R_local = np.broadcast_to(np.eye(3), (F, 3, 3))
        local_pos = np.broadcast_to(joint.offset, (F, 3)).copy()
        for c in pos_names:
            axis = "xyz".index(c[0].lower())
            local_pos[:, axis] += frames[:, joint.channel_start + joint.channels.index(c)]
        if joint.parent < 0:
            R[:, j] = R_local
            p[:, j] = local_pos
        else:
            Rp = R[:, joint.parent]
            R[:, j] = Rp @ R_local
            p[:, j] = p[:, joint.parent] + np.einsum("fij,fj->fi", Rp, local_pos)
    return R, p


def standing_height(bvh: Bvh) -> float:
    """Height of the rest pose (all channels zero), end sites included, in file units."""
    pos = {}
    pts = []
    for j, joint in enumerate(bvh.joints):
        base = pos[joint.parent] if joint.parent >= 0 else np.zeros(3)
        pos[j] = base + joint.offset
        pts.append(pos[j])
        pts.extend(pos[j] + e for e in joint.end_sites)
    y = np.array(pts)[:, 1]
    return float(y.max() - y.min())


def _bone_vector(bvh: Bvh, j: int) -> np.ndarray:
    """The bone from joint j to its farthest child (or end site), in j's own frame."""
    joint = bvh.joints[j]
    ends = [bvh.joints[c].offset for c in joint.children] + list(joint.end_sites)
    if not ends:
        raise UserError(f"BVH bone {joint.name!r} has no child: pick another with bones=...")
    best = max(ends, key=lambda v: float(np.linalg.norm(v)))
    if np.linalg.norm(best) < 1e-9:
        raise UserError(
            f"BVH bone {joint.name!r} has zero length (a helper joint): pick another with bones=..."
        )
    return best


def _limb_frame(bone: np.ndarray) -> np.ndarray:
    """R_joint_from_limb: limb x along the bone; z from the joint axis most across it."""
    x = bone / np.linalg.norm(bone)
    helper = np.eye(3)[int(np.argmin(np.abs(x)))]
    z = helper - x * (helper @ x)
    z /= np.linalg.norm(z)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def choose_bones(
    bvh: Bvh, spec: str, candidates: tuple[tuple[str, ...], ...] = DEFAULT_BONE_CANDIDATES
) -> list[int]:
    names = [j.name for j in bvh.joints]
    lower = {n.lower(): i for i, n in enumerate(names)}
    if spec:
        wanted = [s.strip() for s in spec.split(",") if s.strip()]
        if len(wanted) != N_SENSORS:
            raise UserError(
                f"bones= needs {N_SENSORS} names separated by commas, got {len(wanted)}"
            )
        out = []
        for w in wanted:
            if w.lower() not in lower:
                raise UserError(f"no bone {w!r} in this BVH; its bones are: {', '.join(names)}")
            out.append(lower[w.lower()])
        return out
    out = []
    for names_of_role in candidates:
        found = next((lower[c] for c in names_of_role if c in lower), None)
        if found is None:
            raise UserError(
                "cannot guess the bones of this BVH for the sensors; name five with "
                f"--set bones=A,B,C,D,E; its bones are: {', '.join(names)}"
            )
        out.append(found)
    return out


class BvhMotion(KinematicMotion):
    name = "bvh"

    def __init__(
        self,
        path: str,
        duration_s: float,
        seed: int,
        params: dict[str, Any],
        candidates: tuple[tuple[str, ...], ...] = DEFAULT_BONE_CANDIDATES,
    ):
        super().__init__()
        bvh = parse_bvh(path)
        bones = choose_bones(bvh, str(params.get("bones") or ""), candidates)
        scale = float(params.get("bvh_scale") or 0.0)
        if scale <= 0:
            height = standing_height(bvh)
            if height <= 0:
                raise UserError(f"{path}: the rest pose has no height; set bvh_scale=...")
            scale = STANDING_HEIGHT_M / height
        speed = float(params.get("speed", 1.0))
        smooth_hz = float(params.get("bvh_smooth_hz", 8.0))
        rng = randomness.generator(seed, randomness.STREAM_MOTION)
        self.R_limb_from_sensor = random_rotations(rng, N_SENSORS)

        R_bvh, p_bvh = forward_kinematics(bvh)
        F = len(bvh.frames)
        rate_hz = 1.0 / bvh.frame_time_s
        C = R_GLOBAL_FROM_BVH
        R_global_from_sensor = np.empty((F, N_SENSORS, 3, 3))
        p_sensor = np.empty((F, N_SENSORS, 3))
        for s, j in enumerate(bones):
            bone = _bone_vector(bvh, j)
            R_joint_from_limb = _limb_frame(bone)
            R_g = C @ R_bvh[:, j]  # global <- joint
            R_global_from_sensor[:, s] = R_g @ R_joint_from_limb @ self.R_limb_from_sensor[s]
            mid_bvh = p_bvh[:, j] + np.einsum("fij,j->fi", R_bvh[:, j], 0.5 * bone)
            p_sensor[:, s] = scale * mid_bvh @ C.T
        if smooth_hz > 0 and smooth_hz < 0.45 * rate_hz and F > 12:
            b, a = signal.butter(2, smooth_hz, fs=rate_hz)
            p_sensor = signal.filtfilt(b, a, p_sensor, axis=0)
        self.t_frames_s = np.arange(F) * bvh.frame_time_s / speed
        self.end_s = float(self.t_frames_s[-1])  # motion time of the last frame
        self.ramp_s = min(RAMP_S, self.end_s / 2)
        self.stop_s = self.end_s + self.ramp_s  # real time from which the last frame is held
        self.spline = CubicSpline(self.t_frames_s, p_sensor, axis=0, bc_type="natural")
        self.slerps = [
            Slerp(self.t_frames_s, Rotation.from_matrix(R_global_from_sensor[:, s]))
            for s in range(N_SENSORS)
        ]
        self.segments = [
            {"kind": "moving", "t0_s": 0.0, "t1_s": round(min(self.stop_s, duration_s), 6)}
        ]
        if self.stop_s < duration_s:
            self.segments.append(
                {"kind": "still", "t0_s": round(self.stop_s, 6), "t1_s": round(duration_s, 6)}
            )
        self.info = {
            "bvh": Path(path).name,  # the name only: sidecars must not depend on the machine
            "bones": [bvh.joints[j].name for j in bones],
            "scale_m_per_unit": scale,
            "speed": speed,
            "bvh_frames": F,
            "bvh_rate_hz": rate_hz,
            "plays_s": self.stop_s,
            "ease_s": self.ramp_s,
            "after_end": "holds the last frame",
            "R_limb_from_sensor": np.round(self.R_limb_from_sensor, 12).tolist(),
        }

    def sensor_pose(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = self.motion_time(np.asarray(t_s, dtype=float))
        p = self.spline(t)
        R = np.stack([sl(t).as_matrix() for sl in self.slerps], axis=1)
        return R, p

    def motion_time(self, t_s: np.ndarray) -> np.ndarray:
        """Real time -> motion time: hold, ease in (quintic), play, ease out, hold."""
        w = self.ramp_s
        if w <= 0:
            return np.clip(t_s, 0.0, self.end_s)
        # both ramps equal t - w/2 on [w, end_s]; switch from one to the other in its middle
        start = w * _eased_integral(t_s / w)
        end = self.end_s - w * _eased_integral((self.end_s + w - t_s) / w)
        return np.clip(np.where(t_s < 0.5 * (self.end_s + w), start, end), 0.0, self.end_s)


def _eased_integral(x: np.ndarray) -> np.ndarray:
    """Integral of the quintic smoothstep: 0 below 0, x^6 - 3x^5 + 2.5x^4 on [0, 1], x - 1/2 above."""
    x = np.asarray(x, dtype=float)
    c = np.clip(x, 0.0, 1.0)
    inner = c**4 * (c * (c - 3.0) + 2.5)
    return np.where(x > 1.0, x - 0.5, inner)
