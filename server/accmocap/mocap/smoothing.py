"""Smoothing of gravity readings (DESIGN.md section 2, item 5): the method assumes slow motion,
so a low-pass removes what motion adds on top of gravity.

One second-order Butterworth section (bilinear transform, prewarped), in direct form II
transposed, started in its steady state on the first frame (no start-up transient):
- ``lowpass_causal``: the forward pass only, for live capture (delays the signal a little);
- ``lowpass_zero_phase``: forward, then backward from the steady state on the last frame: no
  delay, for recordings (offline).
Coefficients and state are written out here, not taken from scipy.signal.butter/filtfilt, so the
TypeScript twin (web/src/mocap/smoothing.ts) computes the very same numbers
(shared/vectors/mocap.lowpass).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

DEFAULT_CUTOFF_HZ = 6.0  # Hz: keeps a 1.5 Hz wave, removes most of a step's jolt


def butter2_coefficients(cutoff_hz: float, frame_hz: float) -> tuple[list[float], list[float]]:
    """(b, a) of a 2nd-order Butterworth low-pass, a[0] = 1."""
    if not 0.0 < cutoff_hz < 0.5 * frame_hz:
        raise ValueError(
            f"a low-pass at {cutoff_hz} Hz needs a frame rate above {2 * cutoff_hz} Hz "
            f"(frames come at {frame_hz} Hz)"
        )
    k = math.tan(math.pi * cutoff_hz / frame_hz)
    q = math.sqrt(2.0)
    norm = 1.0 / (1.0 + q * k + k * k)
    b0 = k * k * norm
    return [b0, 2.0 * b0, b0], [1.0, 2.0 * (k * k - 1.0) * norm, (1.0 - q * k + k * k) * norm]


def _steady_state(b: list[float], a: list[float], x0: NDArray[np.float64]) -> NDArray[np.float64]:
    # DF2T with constant input x0 and output x0 (unit DC gain): z2 = (b2 - a2) x0,
    # z1 = (b1 - a1) x0 + z2
    z2 = (b[2] - a[2]) * x0
    return np.stack([(b[1] - a[1]) * x0 + z2, z2])


def lowpass_causal(x: ArrayLike, cutoff_hz: float, frame_hz: float) -> NDArray[np.float64]:
    """Causal low-pass along axis 0 of x (n, ...)."""
    x = np.asarray(x, dtype=np.float64)
    if x.shape[0] == 0:
        return x.copy()
    b, a = butter2_coefficients(cutoff_hz, frame_hz)
    y, _ = signal.lfilter(b, a, x, axis=0, zi=_steady_state(b, a, x[0]))
    return y


def lowpass_zero_phase(x: ArrayLike, cutoff_hz: float, frame_hz: float) -> NDArray[np.float64]:
    """Zero-phase low-pass along axis 0 of x (n, ...): forward, then backward."""
    y = lowpass_causal(x, cutoff_hz, frame_hz)
    if y.shape[0] == 0:
        return y
    return lowpass_causal(y[::-1], cutoff_hz, frame_hz)[::-1].copy()


def frame_rate_hz(t_s: ArrayLike) -> float:
    """The frame rate of frames at times t_s: 1 / the median step."""
    t = np.asarray(t_s, dtype=np.float64)
    if t.size < 2:
        raise ValueError("the frame rate needs at least two frames")
    return float(1.0 / np.median(np.diff(t)))
