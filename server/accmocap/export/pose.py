"""Poses to export: a session's solved take (or an imported clip) at a uniform rate, as every
humanoid bone's R_global_from_limb and head position, in chunks of frames (so an hour-long take
never sits in memory as rotations).

A take's pose at time t is what the session page shows (web/src/ui/SessionPage.tsx): the
range-calibrated frames in g, smoothed by the session's low-pass (`smoothing_hz`, default
accmocap.mocap.smoothing.DEFAULT_CUTOFF_HZ; zero phase over the whole take), linearly
interpolated at t on the take's own clock, turned into R_global_from_limb per bone by
accmocap.mocap.solve.solve_frames (the Python twin of web/src/mocap/solve.ts) through the bone's
mounting calibration, with the bone's twist keys at t. A bone without a sensor or a mounting
calibration keeps its rest pose (relative to its parent), as every humanoid bone without a rig
bone does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from accmocap.errors import UserError
from accmocap.export.skeleton import Skeleton, humanoid_skeleton
from accmocap.signal import SIGNAL

POSITIONS = ("s1", "s2", "s3", "s4", "s5")
DEFAULT_FPS = 60.0
CHUNK_FRAMES = 4096  # frames solved and written at a time: memory stays flat

# times (n,) on the source's clock -> R_global_from_limb (n, rig bones, 3, 3)
RigPoseFn = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass
class PoseSource:
    """Where poses come from: the rig bones that move, and their rotations at any times."""

    rig: dict[str, Any] | None
    driven: NDArray[np.bool_]  # (rig bones,): this bone has a sensor (or a clip joint)
    rig_pose: RigPoseFn
    t0_s: float  # the first time of the source (the take's first frame, the clip's 0)
    duration_s: float


@dataclass
class ExportFrames:
    """Which frames to write: `count` frames at `fps` from `start_s` on the source's clock."""

    start_s: float
    fps: float
    count: int

    def times(self, first: int, stop: int) -> NDArray[np.float64]:
        return self.start_s + np.arange(first, stop, dtype=np.float64) / self.fps


def export_frames(
    source: PoseSource,
    fps: float = DEFAULT_FPS,
    start_s: float | None = None,
    end_s: float | None = None,
) -> ExportFrames:
    """The frames of [start_s, end_s] (seconds from the source's first frame; default: all)."""
    if not (math.isfinite(fps) and 1.0 <= fps <= 1000.0):
        raise UserError(f"the frame rate must be between 1 and 1000 frames per second, not {fps}")
    start = 0.0 if start_s is None else float(start_s)
    end = source.duration_s if end_s is None else float(end_s)
    if not (math.isfinite(start) and math.isfinite(end)):
        raise UserError("start and end must be numbers of seconds")
    start, end = max(start, 0.0), min(end, source.duration_s)
    if end < start:
        raise UserError(
            f"the range {start:g} s to {end:g} s is empty: the take is {source.duration_s:.3f} s long"
        )
    count = math.floor((end - start) * fps + 1e-6) + 1
    return ExportFrames(source.t0_s + start, float(fps), count)


def _bone_sensor(document: Mapping[str, Any], name: str) -> int:
    cal = (document.get("mounting_calibrations") or {}).get(name)
    pos = ((document.get("sensor_assignment") or {}).get(name) or {}).get("position")
    return POSITIONS.index(pos) if cal and pos in POSITIONS else -1


def _mounting(document: Mapping[str, Any], name: str) -> NDArray[np.float64]:
    cal = (document.get("mounting_calibrations") or {}).get(name) or {}
    R = np.asarray(cal.get("R_limb_from_sensor", np.eye(3)), dtype=np.float64).reshape(3, 3)
    if not np.all(np.isfinite(R)):
        raise UserError(f"the mounting calibration of {name!r} has NaN in it: calibrate it again")
    return R


def smoothing_cutoff_hz(document: Mapping[str, Any], frame_hz: float) -> float | None:
    """The session page's rule: `smoothing_hz` if a number, else the default; none when it is
    not below half the frame rate (or not positive)."""
    from accmocap.mocap.smoothing import DEFAULT_CUTOFF_HZ

    value = document.get("smoothing_hz")
    cutoff = float(value) if isinstance(value, (int, float)) else DEFAULT_CUTOFF_HZ
    return cutoff if 0 < cutoff < frame_hz / 2 else None


def take_source(
    document: Mapping[str, Any], t_s: NDArray[np.float64], values_g: NDArray[np.float64]
) -> PoseSource:
    """A take's poses: its frames (t_s (n,), values in g (n, 15: the contract's data slots))
    solved as the page does."""
    from accmocap.mocap.smoothing import frame_rate_hz, lowpass_zero_phase
    from accmocap.mocap.solve import SolveBone, solve_frames
    from accmocap.mocap.twist import twist_at

    t = np.asarray(t_s, dtype=np.float64)
    v = np.asarray(values_g, dtype=np.float64)
    C = SIGNAL.data_slots
    if t.ndim != 1 or v.shape != (t.size, C):
        raise UserError(f"frames need a time and {C} values per row; got {v.shape}")
    if t.size < 2:
        raise UserError("the take has fewer than two frames: nothing to export")
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise UserError("the take's frame times are not increasing: decode the recording again")
    if not np.all(np.isfinite(v)):
        raise UserError("the take's values have NaN or infinity: decode the recording again")
    rig = document.get("rig") or {}
    names = [b["name"] for b in rig.get("bones") or []]
    bones = [SolveBone(_bone_sensor(document, n), _mounting(document, n)) for n in names]
    cutoff = smoothing_cutoff_hz(document, frame_rate_hz(t))
    if cutoff is not None:
        # the filter is per column, so smoothing the columns once equals the solver's per-bone
        # smoothing; chunks are then solved without it
        v = lowpass_zero_phase(v, cutoff, frame_rate_hz(t))
    keys: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
    for n in names:
        ks = sorted(
            (float(k["t_s"]), float(k["twist_rad"]))
            for k in document.get("twist_keys") or []
            if k.get("bone") == n
        )
        keys.append((np.array([k[0] for k in ks]), np.array([k[1] for k in ks])))

    def rig_pose(times: NDArray[np.float64]) -> NDArray[np.float64]:
        vi = np.empty((times.size, C))
        for c in range(C):
            vi[:, c] = np.interp(times, t, v[:, c])
        twist = np.stack([twist_at(kt, kv, times) for kt, kv in keys], axis=1) if keys else None
        R, _ = solve_frames(vi, bones, twist)
        return R

    driven = np.array([b.sensor >= 0 for b in bones], dtype=bool)
    return PoseSource(rig, driven, rig_pose, float(t[0]), float(t[-1] - t[0]))


def humanoid_rotations(
    skel: Skeleton, R_rig: NDArray[np.float64], driven: Sequence[bool]
) -> NDArray[np.float64]:
    """(n, B, 3, 3) R_global_from_limb of every humanoid bone from the rig's (n, rig bones, 3, 3):
    a driven bone takes its rig bone's; any other keeps its rest pose relative to its parent."""
    n = R_rig.shape[0]
    B = len(skel.names)
    R = np.empty((n, B, 3, 3))
    for i, p in enumerate(skel.parents):
        r = skel.source[i]
        if r >= 0 and driven[r]:
            R[:, i] = R_rig[:, r]
        elif p < 0:
            R[:, i] = skel.R_rest[i]
        else:
            # W_parent = R_parent R_rest_parent^T, then R = W_parent R_rest
            R[:, i] = R[:, p] @ (skel.R_rest[p].T @ skel.R_rest[i])
    return R


def world_from_rest(skel: Skeleton, R: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, B, 3, 3) W = R R_rest^T: each bone's rotation from the rest pose (global frame)."""
    return R @ np.swapaxes(skel.R_rest, -1, -2)


@dataclass
class PoseChunk:
    first: int  # index of the chunk's first frame
    times_s: NDArray[np.float64]  # (c,), on the source's clock
    R: NDArray[np.float64]  # (c, B, 3, 3) R_global_from_limb
    heads_m: NDArray[np.float64]  # (c, B, 3), global


def iter_poses(
    source: PoseSource,
    frames: ExportFrames,
    chunk: int = CHUNK_FRAMES,
    skel: Skeleton | None = None,
) -> Iterator[PoseChunk]:
    from accmocap.mocap.chain import chain_positions

    skel = skel or humanoid_skeleton(source.rig)
    for first in range(0, frames.count, chunk):
        stop = min(first + chunk, frames.count)
        times = frames.times(first, stop)
        R = humanoid_rotations(skel, source.rig_pose(times), source.driven)
        heads, _ = chain_positions(R, skel.parents, skel.length_m, skel.offset_m, skel.root_m)
        yield PoseChunk(first, times, R, heads)
