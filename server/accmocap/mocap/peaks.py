"""Acceleration curves and their peaks, for retiming (DESIGN.md section 2 item 6, section 5).

Two kinds of curve meet on the peak timeline:
- a take's sensor: ``|a| - 1`` of range-calibrated readings in g (no mounting calibration
  needed: the magnitude does not depend on how the sensor sits on the limb);
- an animation's point (a bone's head, or where a sensor sits along the bone): the paper's
  ``|d²x/dt²|`` (m/s²), and the specific force ``|d²x/dt² − g| / g`` that an accelerometer there
  would read (g; 1 at rest), which is the one to compare with a sensor (DESIGN.md section 5).

Peaks are picked with ``scipy.signal.find_peaks`` on the curve lightly smoothed (the zero-phase
low-pass of smoothing.py), with a minimum spacing in seconds and a minimum prominence: the
largest of an absolute floor, ``noise_factor`` noise floors, and ``relative_prominence`` of the
smoothed curve's range. The noise floor is measured from the raw curve itself: the robust
standard deviation (1.4826 MAD) of its first differences, divided by sqrt(2), which is the
standard deviation of white noise on it and hardly sees the motion (slow next to the frames).

TypeScript twin: web/src/mocap/peaks.ts (shared/vectors/mocap.peaks, mocap.point_curves).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from accmocap.mocap.smoothing import lowpass_zero_phase

G_MPS2 = 9.80665  # standard gravity, m/s²; global z is up (DESIGN.md section 2)
MAD_TO_STD = 1.4826  # robust standard deviation from the median absolute deviation


@dataclass
class PeakSettings:
    smooth_hz: float = 6.0  # Hz, zero-phase low-pass before picking (0: none)
    min_spacing_s: float = 0.2  # s, at least this far apart (the higher one wins)
    noise_factor: float = 5.0  # prominence of at least this many noise floors
    relative_prominence: float = 0.08  # ... and this fraction of the smoothed curve's range
    min_prominence: float = 1e-3  # ... and at least this, in the curve's own units


@dataclass
class Peaks:
    index: NDArray[np.int64]  # frame index of each peak, increasing
    t_s: NDArray[np.float64]  # its time, s
    height: NDArray[np.float64]  # the smoothed curve there, curve units
    prominence: NDArray[np.float64]  # curve units
    noise_floor: float  # curve units: the raw curve's white-noise standard deviation
    threshold: float  # the prominence a peak needed, curve units
    smoothed: NDArray[np.float64] = field(repr=False, default_factory=lambda: np.zeros(0))


def sensor_curve_g(a_g: ArrayLike) -> NDArray[np.float64]:
    """|a| − 1 of range-calibrated readings (n, 3) in g: 0 at rest, whatever the mounting."""
    return np.linalg.norm(np.asarray(a_g, dtype=np.float64), axis=-1) - 1.0


def point_acceleration_mps2(p_m: ArrayLike, frame_hz: float) -> NDArray[np.float64]:
    """d²x/dt² (n, 3) of a point's positions (n, 3) in metres at frame_hz, by central
    differences; the first and last frame repeat their neighbour's."""
    p = np.asarray(p_m, dtype=np.float64)
    if p.shape[0] < 3:
        raise ValueError("an acceleration needs at least three frames")
    out = np.empty_like(p)
    out[1:-1] = (p[2:] - 2.0 * p[1:-1] + p[:-2]) * (frame_hz * frame_hz)
    out[0] = out[1]
    out[-1] = out[-2]
    return out


def point_accel_magnitude_mps2(p_m: ArrayLike, frame_hz: float) -> NDArray[np.float64]:
    """The paper's |d²x/dt²| of a point, m/s²."""
    return np.linalg.norm(point_acceleration_mps2(p_m, frame_hz), axis=-1)


def point_specific_force_g(p_m: ArrayLike, frame_hz: float) -> NDArray[np.float64]:
    """|d²x/dt² − g| / g of a point (global z up): what an accelerometer there reads, in g."""
    acc = point_acceleration_mps2(p_m, frame_hz)
    acc[:, 2] += G_MPS2  # minus g, g = (0, 0, −G)
    return np.linalg.norm(acc, axis=-1) / G_MPS2


def turn_rate(f: ArrayLike, frame_hz: float) -> NDArray[np.float64]:
    """How fast a 3-axis specific force (n, 3) turns, weighted by its size: |f × f'| / |f|, in
    the units of f per second (|f| times the angular rate of its direction; at rest, 1 g,
    rad/s), f' by central differences (one-sided at the ends). A fixed rotation of the frame
    (a sensor's mounting) leaves it unchanged, so a sensor's readings and an animation's
    specific force in its bone's frame give the same curve; where |f| is near 0 it goes to 0
    instead of the direction's noise."""
    x = np.asarray(f, dtype=np.float64)
    if x.shape[0] < 2:
        return np.zeros(x.shape[0])
    d = np.gradient(x, axis=0) * frame_hz
    size = np.linalg.norm(x, axis=-1)
    return np.linalg.norm(np.cross(x, d), axis=-1) / np.maximum(size, 1e-9)


def bone_specific_force_g(
    p_m: ArrayLike, bone_rot: ArrayLike, frame_hz: float
) -> NDArray[np.float64]:
    """The specific force (d²x/dt² − g) / g (n, 3) of a point (n, 3, metres, global z up) in
    its bone's frame, bone_rot (n, 3, 3) global <- bone: what a sensor riding the bone reads,
    up to its mounting rotation (which turn_rate does not see)."""
    f = point_acceleration_mps2(p_m, frame_hz) / G_MPS2
    f[:, 2] += 1.0
    return np.einsum("nji,nj->ni", np.asarray(bone_rot, dtype=np.float64), f)


def turn_curve(
    f: ArrayLike, frame_hz: float, turn_hz: float, smooth_hz: float
) -> NDArray[np.float64]:
    """The turn curve of retiming (a channel beside |a| − 1): the 3-axis specific force (n, 3)
    low-passed at turn_hz (the slow tilt of a limb, where a sensor and an animation agree best),
    its turn_rate, low-passed at smooth_hz (0: neither low-pass)."""
    x = np.asarray(f, dtype=np.float64)
    if turn_hz > 0 and x.shape[0]:
        x = lowpass_zero_phase(x, min(turn_hz, 0.45 * frame_hz), frame_hz)
    out = turn_rate(x, frame_hz)
    if smooth_hz > 0 and out.size:
        out = lowpass_zero_phase(out, min(smooth_hz, 0.45 * frame_hz), frame_hz)
    return out


def noise_floor(x: ArrayLike) -> float:
    """White-noise standard deviation of a curve, from the MAD of its first differences."""
    d = np.diff(np.asarray(x, dtype=np.float64))
    if d.size == 0:
        return 0.0
    return float(MAD_TO_STD * np.median(np.abs(d - np.median(d))) / math.sqrt(2.0))


def find_curve_peaks(
    x: ArrayLike,
    frame_hz: float,
    t_s: ArrayLike | None = None,
    settings: PeakSettings | None = None,
) -> Peaks:
    """Peaks of a curve sampled at frame_hz (times t_s, default i / frame_hz)."""
    s = settings or PeakSettings()
    raw = np.asarray(x, dtype=np.float64)
    t = np.arange(raw.size) / frame_hz if t_s is None else np.asarray(t_s, dtype=np.float64)
    if s.smooth_hz > 0 and raw.size:
        smooth = lowpass_zero_phase(raw, min(s.smooth_hz, 0.45 * frame_hz), frame_hz)
    else:
        smooth = raw.copy()
    floor = noise_floor(raw)
    spread = float(smooth.max() - smooth.min()) if smooth.size else 0.0
    threshold = max(s.min_prominence, s.noise_factor * floor, s.relative_prominence * spread)
    distance = max(1.0, s.min_spacing_s * frame_hz)
    idx, props = signal.find_peaks(smooth, distance=distance, prominence=threshold)
    return Peaks(
        index=idx.astype(np.int64),
        t_s=t[idx],
        height=smooth[idx],
        prominence=np.asarray(props["prominences"], dtype=np.float64),
        noise_floor=floor,
        threshold=threshold,
        smoothed=smooth,
    )
