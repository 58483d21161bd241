"""DC restoration: identify the sound card's AC coupling from the sync channel and undo it.

DESIGN.md section 1. The right channel is a known square wave that went through the same
high-pass as the left channel, so its droop between edges tells the path's time constants. We fold
many cycles of it on their edges, take the median, and fit the periodic steady-state response of a
first- and of a second-order high-pass to a square wave (corner, Q, amplitude); the better fit is
the coupling. The left channel is then filtered with its exact inverse (which integrates, so the
caller re-anchors every cycle on the reference slot; see slots.py).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from accmocap.decode.sync import Cycles
from accmocap.decode.tuning import tuning

try:  # built by `pip install -e .` where a C compiler exists (setup.py); optional
    from accmocap.decode import _kernels
except ImportError:  # pragma: no cover - exercised on machines without a compiler
    _kernels = None

# No scipy here: `scipy.signal` alone costs ~0.5 s and ~80 MB of a decode's start and
# `scipy.optimize` 0.4 s (issue 9 item 8); the fit is a small Levenberg-Marquardt of its own
# (coupling.ts's), and only the fallback without the C kernel imports scipy.signal's lfilter.

FOLD_POINTS = int(
    tuning("coupling", "fold_points")
)  # grid points per cycle of the folded sync profile
# Part of each half cycle the fit uses: away from the edges, where the anti-aliasing filter
# rings and the 555 jitters.
FIT_FROM, FIT_TO = tuning("coupling", "fit_from"), tuning("coupling", "fit_to")
# Below this corner the path counts as DC coupled: nothing to undo.
DC_COUPLED_BELOW_HZ = tuning("coupling", "dc_coupled_below_hz")
# A second-order model must explain the droop this much better to be kept.
SECOND_ORDER_GAIN = tuning("coupling", "second_order_gain")
# The coarse grid the fit starts from (shared/decoder.json).
GRID_CORNERS = int(tuning("coupling", "grid_corners"))
GRID_LOW_HZ, GRID_HIGH_HZ = tuning("coupling", "grid_low_hz"), tuning("coupling", "grid_high_hz")
Q_FIRST_ORDER = tuning("coupling", "q_first_order")
GRID_QS = [0.08, 0.15, 0.3, 0.45, 0.5, 0.6, Q_FIRST_ORDER, 0.9, 1.2, 2.0]
# Bounds of the fit (coupling.ts has the same).
CORNER_BOUNDS_HZ = (0.01, 200.0)
Q_BOUNDS = (0.02, 10.0)


@dataclass(frozen=True)
class Coupling:
    order: int  # 0 DC coupled, 1 or 2 stages
    corner_hz: float  # Hz, the high-pass corner (order 2: the natural frequency)
    q: float  # quality factor of the second-order model (0.5 for two equal real poles)
    sync_amplitude_fs: float  # half the sync swing before the coupling, full-scale units
    fit_rms_fs: float  # rms residual of the fit on the folded sync, full-scale units

    def to_dict(self) -> dict[str, float | int]:
        return asdict(self)


def analog_highpass(order: int, corner_hz: float, q: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of the analog high-pass in s: s/(s+w) or s^2/(s^2 + (w/Q) s + w^2)."""
    w = 2 * np.pi * corner_hz
    if order == 1:
        return np.array([1.0, 0.0]), np.array([1.0, w])
    if order == 2:
        return np.array([1.0, 0.0, 0.0]), np.array([1.0, w / q, w * w])
    raise ValueError(f"coupling order must be 1 or 2, not {order}")


def digital_highpass(coupling: Coupling, fs_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The coupling as a digital filter at the recording's rate (bilinear transform)."""
    b, a = analog_highpass(coupling.order, coupling.corner_hz, coupling.q)
    return bilinear(b, a, fs_hz)


def bilinear(b: np.ndarray, a: np.ndarray, fs_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """scipy.signal.bilinear (1.17), step for step and so to the bit (test_coupling holds it
    to scipy's), without importing scipy.signal: (b, a) of an analog filter in s, highest power
    first, to (bz, az) in z^-1, normalised so that az[0] = 1."""
    b, a = np.trim_zeros(np.atleast_1d(b), "f"), np.trim_zeros(np.atleast_1d(a), "f")
    # the factor 2 fs split between numerator and denominator, as scipy does (overflow)
    fac = np.sqrt(fs_hz * 2)
    zp1 = np.polynomial.Polynomial((+1, 1)) / fac
    zm1 = np.polynomial.Polynomial((-1, 1)) * fac
    n = max(len(a), len(b)) - 1
    num = sum(b_ * zp1 ** (n - q) * zm1**q for q, b_ in enumerate(b[::-1]))
    den = sum(a_ * zp1 ** (n - p) * zm1**p for p, a_ in enumerate(a[::-1]))
    bz, az = num.coef[::-1].copy(), den.coef[::-1].copy()
    return np.asarray(bz / az[0], float), np.asarray(az / az[0], float)


def square_response(
    order: int, corner_hz: float, q: float, cycle_hz: float, points: int
) -> np.ndarray:
    """Periodic steady-state response of the high-pass to a square wave that is -1 in the first
    half cycle and +1 in the second, on a grid of ``points`` per cycle (exact for the bilinear
    filter on that grid: the spectrum of a periodic signal times the frequency response)."""
    spec, s = _square_spectrum(points, cycle_hz)
    w = 2 * np.pi * corner_hz
    if order == 1:
        h = s / (s + w)
    else:
        h = s * s / (s * s + s * w / q + w * w)
    return np.fft.irfft(spec * h, n=points)


@functools.lru_cache(maxsize=8)
def _square_spectrum(points: int, cycle_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The square wave's spectrum and s = j omega on the grid, the same for every corner and Q
    of a fit (computed once per fit rather than for each of its ~300 evaluations)."""
    fs_grid = points * cycle_hz
    sq = np.ones(points)
    sq[: points // 2] = -1.0
    spec = np.fft.rfft(sq)
    k = np.arange(spec.size)
    # bilinear transform: digital frequency k/points maps to analog 2 fs tan(pi k / points)
    with np.errstate(over="ignore"):
        omega = 2 * fs_grid * np.tan(np.minimum(np.pi * k / points, np.pi / 2 - 1e-9))
    s = 1j * omega
    spec.flags.writeable = False
    s.flags.writeable = False
    return spec, s


def fold_sync(sync: np.ndarray, cycles: Cycles, points: int = FOLD_POINTS) -> np.ndarray:
    """Median of the sync channel over many cycles, each half cycle resampled on its own edges."""
    half = points // 2
    u = np.arange(half) / half
    t1 = cycles.fall[:, None] + (cycles.rise - cycles.fall)[:, None] * u[None, :]
    t2 = cycles.rise[:, None] + (cycles.next_fall - cycles.rise)[:, None] * u[None, :]
    t = np.concatenate([t1, t2], axis=1)
    i0 = np.floor(t).astype(np.int64)
    i0 = np.clip(i0, 0, sync.size - 2)
    frac = t - i0
    vals = sync[i0] * (1 - frac) + sync[i0 + 1] * frac
    return np.median(vals, axis=0)


def _fit_mask(points: int) -> np.ndarray:
    half = points // 2
    u = np.arange(half) / half
    return (u >= FIT_FROM) & (u <= FIT_TO)


def identify_coupling(profile: np.ndarray, cycle_hz: float) -> Coupling:
    """Fit first- and second-order high-pass models to the folded sync profile."""
    points = profile.size
    half = points // 2
    # The antisymmetric part: a linear time-invariant path keeps x(t + T/2) = -x(t) of a 50 %
    # square wave; what is not antisymmetric (DC offsets, even harmonics) is not the coupling.
    anti = 0.5 * (profile[:half] - profile[half:])
    mask = _fit_mask(points)
    p = anti[mask]

    def project(order: int, corner_hz: float, q: float) -> tuple[float, np.ndarray]:
        g = square_response(order, corner_hz, q, cycle_hz, points)[:half][mask]
        amp = float(np.dot(g, p) / np.dot(g, g))
        return amp, p - amp * g

    def fit(order: int) -> tuple[float, float, float, float]:
        corners = np.geomspace(GRID_LOW_HZ, GRID_HIGH_HZ, GRID_CORNERS)
        qs = [Q_FIRST_ORDER] if order == 1 else GRID_QS
        best = None
        for fc in corners:
            for q in qs:
                _, r = project(order, fc, q)
                cost = float(np.dot(r, r))
                if best is None or cost < best[0]:
                    best = (cost, fc, q)
        assert best is not None
        _, fc0, q0 = best
        fc, q = _levenberg_marquardt(project, order, float(fc0), float(q0))
        amp, r = project(order, fc, q)
        return fc, q, amp, float(np.sqrt(np.mean(r * r)))

    fc1, _, amp1, rms1 = fit(1)
    fc2, q2, amp2, rms2 = fit(2)
    if rms2 < SECOND_ORDER_GAIN * rms1 and fc2 >= DC_COUPLED_BELOW_HZ:
        return Coupling(2, fc2, q2, abs(amp2), rms2)
    if fc1 < DC_COUPLED_BELOW_HZ:
        return Coupling(0, 0.0, 0.7071, abs(amp1), rms1)
    return Coupling(1, fc1, 0.7071, abs(amp1), rms1)


def _levenberg_marquardt(
    project: Callable[[int, float, float], tuple[float, np.ndarray]],
    order: int,
    fc0: float,
    q0: float,
) -> tuple[float, float]:
    """(corner, Q) minimising the projected residual, from the grid's best (fc0, q0).

    Levenberg-Marquardt on log(corner) (and log(Q) for order 2) within the bounds, with a
    central-difference Jacobian: step for step the fit of web/src/dsp/coupling.ts, so the twins
    share one algorithm (it was scipy.optimize.least_squares, whose import alone cost 0.4 s of
    every decode: issue 9 item 8). A two-parameter problem: plain floats, no linear algebra.
    """
    dims = 1 if order == 1 else 2
    lo = (np.log(CORNER_BOUNDS_HZ[0]), np.log(Q_BOUNDS[0]))
    hi = (np.log(CORNER_BOUNDS_HZ[1]), np.log(Q_BOUNDS[1]))
    theta = [float(np.log(fc0)), float(np.log(q0))]

    def params(th: list[float]) -> tuple[float, float]:
        return float(np.exp(th[0])), Q_FIRST_ORDER if dims == 1 else float(np.exp(th[1]))

    def residual(th: list[float]) -> np.ndarray:
        return project(order, *params(th))[1]

    r = residual(theta)
    c = float(np.dot(r, r))
    lam = 1e-3
    h = 1e-6
    for _ in range(200):
        jac = []
        for d in range(dims):
            tp, tm = list(theta), list(theta)
            tp[d] += h
            tm[d] -= h
            jac.append((residual(tp) - residual(tm)) / (2 * h))
        a00 = float(np.dot(jac[0], jac[0]))
        a01 = float(np.dot(jac[0], jac[1])) if dims == 2 else 0.0
        a11 = float(np.dot(jac[1], jac[1])) if dims == 2 else 1.0
        b0 = -float(np.dot(jac[0], r))
        b1 = -float(np.dot(jac[1], r)) if dims == 2 else 0.0
        improved = False
        step = 0.0
        for _ in range(30):
            d00 = a00 * (1 + lam)
            d11 = a11 * (1 + lam)
            if dims == 2:
                det = d00 * d11 - a01 * a01
                s0, s1 = (b0 * d11 - a01 * b1) / det, (d00 * b1 - a01 * b0) / det
            else:
                s0, s1 = b0 / d00, 0.0
            trial = [theta[0] + s0, theta[1] + s1]
            for d in range(dims):
                trial[d] = min(max(trial[d], lo[d]), hi[d])
            rt = residual(trial)
            ct = float(np.dot(rt, rt))
            if ct < c:
                step = float(np.hypot(trial[0] - theta[0], trial[1] - theta[1]))
                rel_drop = (c - ct) / max(c, 1e-300)
                theta, r, c = trial, rt, ct
                lam = max(lam / 3, 1e-12)
                improved = True
                if rel_drop < 1e-15:
                    step = 0.0
                break
            lam *= 4
        if not improved or step < 1e-13:
            break
    return params(theta)


class InverseCoupling:
    """The exact inverse of the identified coupling, applied block by block.

    H(z) = g (1 - z^-1)^n / A(z), so H^-1 = (A(z) / g) / (1 - z^-1)^n: an FIR followed by n
    running sums, run as one recursive filter. The running sums are integrators: their constants
    (and, for n = 2, a slope) are arbitrary, which is why every cycle is re-anchored on the
    reference slot afterwards (slots.reanchor).
    """

    def __init__(self, coupling: Coupling, fs_hz: float, use_kernel: bool = True) -> None:
        self.order = coupling.order
        if self.order == 0:
            return
        b, a = digital_highpass(coupling, fs_hz)
        self._b = a / b[0]
        self._a = np.array([1.0, -1.0]) if self.order == 1 else np.array([1.0, -2.0, 1.0])
        self._zi = np.zeros(max(self._a.size, self._b.size) - 1)
        # restore.py's C kernel runs the same filter (to 1e-9, test_restore_kernel) and spares
        # the analysis scipy.signal's import: 0.5 s and 80 MB of every decode (issue 9 item 8)
        self._kernel = _kernels if use_kernel else None
        self._state = np.zeros(self._b.size - 1 + self.order)

    def process(self, y: np.ndarray) -> np.ndarray:
        """Restore one block (float64 out); blocks must be consecutive."""
        if self.order == 0:
            return np.asarray(y, dtype=np.float64)
        if self._kernel is not None:
            # the kernel reads float32: for samples that are float32 (all a WAV has) exactly
            block = np.ascontiguousarray(y, dtype=np.float32)
            if np.array_equal(block, y):
                out = np.empty(block.size)
                self._kernel.inverse_coupling(block, 0, 1, out, self._b, self._state, self.order)
                return out
        from scipy.signal import lfilter  # without the kernel only

        x, self._zi = lfilter(self._b, self._a, np.asarray(y, dtype=np.float64), zi=self._zi)
        return x
