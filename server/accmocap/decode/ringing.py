"""The anti-aliasing filter's ringing: measured on the sync channel, taken out of the slot levels.

DESIGN.md section 1: a steep linear-phase anti-aliasing filter rings at every slot transition.
At 44.1 or 48 kHz a slot is 45-50 samples and its settled middle is clean; at 8 kHz a slot is 8
samples and the ringing of both neighbouring transitions reaches into every window, so a window
average is a weighted sum of the slot and its neighbours. The path is linear and time-invariant,
so every transition rings alike: the sync channel (restored like the data) shows that step
response S at sub-sample resolution, because its edges fall at every fractional phase. Knowing S
and where each boundary lies, the window averages are a known linear mix of the slot levels,
which we unmix (a few fixed-point steps; the mix is close to the identity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from accmocap.decode.sync import Cycles
from accmocap.decode.tuning import tuning

PHASES = int(
    tuning("ringing", "phases")
)  # fractional phases of a boundary relative to the sample grid
U_STEP = tuning("ringing", "u_step")  # grid step (samples) of the tabulated window integral
REACH = int(
    tuning("ringing", "reach")
)  # boundaries on each side of a slot whose ringing is taken into account
MIN_LEAK = tuning(
    "ringing", "min_leak"
)  # below this worst-case leak the correction is skipped (fast path)
# Only slots shorter than this (samples) are corrected: from ~15 kHz up the settled middle of a
# slot is clean, and there the measurement's own small bias (the restored sync's residual droop,
# ~1e-3 of the swing near an edge) would cost more than the ringing (measured over the matrix:
# at 22 and 48 kHz with 25 Hz coupling the correction made the max error worse, at 8 kHz it cut
# the mean error from 0.27 to 0.06 degrees).
MAX_SAMPLES_PER_SLOT = tuning("ringing", "max_samples_per_slot")
ITERATIONS = int(tuning("ringing", "iterations"))


@dataclass
class StepResponse:
    half_width: float  # samples: S is 0 before -half_width and 1 after it
    tau: np.ndarray  # (m,) grid of S, samples from the 50 % crossing
    s: np.ndarray  # (m,) step response
    u: np.ndarray  # (k,) grid of the window integral
    q: np.ndarray  # (PHASES, k) integral of the sampled (zero-order-held) step response


def measure_step_response(xs: np.ndarray, cycles: Cycles, half_width: int) -> StepResponse | None:
    """S(tau) from the restored sync: the samples near every edge, measured from a baseline
    through the plateaus (the middle of each half cycle, so the ringing has died there), scaled
    by the square wave's swing and binned by their distance from the edge."""
    from accmocap.decode.slots import slot_levels  # a sibling; imported late to keep layers flat
    from accmocap.decode.sync import slot_bounds

    k = half_width
    n_cyc = cycles.fall.size
    if n_cyc < 50:
        return None
    bounds = slot_bounds(cycles)
    lv, ce = slot_levels(xs, bounds)
    lo, hi = lv[:, 2:6].mean(axis=1), lv[:, 10:14].mean(axis=1)
    t_lo, t_hi = ce[:, 2:6].mean(axis=1), ce[:, 10:14].mean(axis=1)
    # the swing, less the drift between the two plateaus
    swing = float(np.median(hi - np.interp(t_hi, t_lo, lo)))
    if swing <= 0:
        return None
    # the square wave's midline drifts with the inverse filter's integration constants
    t_mid = np.concatenate([t_lo, t_hi])
    v_mid = np.concatenate([lo + 0.5 * swing, hi - 0.5 * swing])
    order = np.argsort(t_mid)
    t_mid, v_mid = t_mid[order], v_mid[order]
    # only cycles inside a run of whole cycles: across a dropped or repeated run the restored
    # sync jumps, and the midline between plateaus would be wrong there
    joined = np.abs(cycles.fall[1:] - cycles.next_fall[:-1]) < 1.0
    inner = np.zeros(n_cyc, dtype=bool)
    inner[1:-1] = joined[:-1] & joined[1:]
    edges = np.concatenate([cycles.fall[inner], cycles.rise[inner]])
    sign = np.concatenate([-np.ones(inner.sum()), np.ones(inner.sum())])
    ok = (edges - k - 1 >= 0) & (edges + k + 2 < xs.size)
    edges, sign = edges[ok], sign[ok]
    if edges.size < 50:
        return None
    base = np.floor(edges).astype(np.int64)
    off = np.arange(-k, k + 2)
    pos = base[:, None] + off[None, :]
    tau = pos - edges[:, None]
    mid = np.interp(pos.astype(float), t_mid, v_mid)
    norm = 0.5 + sign[:, None] * (xs[pos] - mid) / swing
    inside = np.abs(tau) <= k
    bins = np.arange(-k, k + 1e-9, 1.0 / PHASES)
    idx = np.clip(np.round((tau[inside] + k) * PHASES).astype(np.int64), 0, bins.size - 1)
    sums = np.bincount(idx, weights=norm[inside], minlength=bins.size)
    counts = np.bincount(idx, minlength=bins.size)
    have = counts > 0
    if have.sum() < bins.size // 2:
        return None
    s = np.interp(bins, bins[have], sums[have] / counts[have])
    s[0], s[-1] = 0.0, 1.0  # pin the ends: wholly before and after the edge
    return _tabulate(bins, s, float(k))


def _tabulate(tau: np.ndarray, s: np.ndarray, k: float) -> StepResponse:
    """Q_phi(u) = integral to u of S(round(u' + phi) - phi) du', on a (phase, u) grid."""
    umax = k + 1.0
    u = np.arange(-umax, umax + 1e-9, U_STEP)
    phi = (np.arange(PHASES) + 0.5) / PHASES
    # integrand on a fine grid, then the running integral (trapezoid is exact enough here)
    arg = np.round(u[None, :] + phi[:, None]) - phi[:, None]
    f = np.interp(arg, tau, s, left=0.0, right=1.0)
    q = np.concatenate(
        [np.zeros((PHASES, 1)), np.cumsum(0.5 * (f[:, 1:] + f[:, :-1]) * U_STEP, axis=1)], axis=1
    )
    return StepResponse(k, tau, s, u, q)


def _window_mean(step: StepResponse, a: np.ndarray, b: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Mean over the window [a, b) of the zero-order-held response to a unit step at beta."""
    phase = np.clip(((beta % 1.0) * PHASES).astype(np.int64), 0, PHASES - 1)
    u0 = step.u[0]
    umax = step.u[-1]

    def q_at(x: np.ndarray) -> np.ndarray:
        xc = np.clip(x, u0, umax)
        pos = (xc - u0) / U_STEP
        i = np.clip(np.floor(pos).astype(np.int64), 0, step.u.size - 2)
        frac = pos - i
        qa = step.q[phase, i]
        qb = step.q[phase, i + 1]
        val = qa + (qb - qa) * frac
        return val + np.maximum(x - umax, 0.0)

    return (q_at(b - beta) - q_at(a - beta)) / (b - a)


def leak_weights(
    step: StepResponse, bounds: np.ndarray, win_a: np.ndarray, win_b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """E[c, k, d]: how much the step at boundary (k + d) leaks into slot k's window average,
    beyond the ideal (1 for boundaries before the window, 0 after), d = -REACH+1 .. REACH.

    ``bounds`` (c, 17) per cycle; boundaries of neighbouring cycles continue the sequence.
    """
    c, slots = win_a.shape
    flat_bounds = np.concatenate([bounds[:, :-1].ravel(), bounds[-1:, -1]])  # (c*16 + 1,)
    a = win_a.ravel()
    b = win_b.ravel()
    q = np.arange(a.size)
    ds = np.arange(-REACH + 1, REACH + 1)
    out = np.zeros((a.size, ds.size))
    for i, d in enumerate(ds):
        j = q + d
        valid = (j >= 0) & (j < flat_bounds.size)
        jj = np.clip(j, 0, flat_bounds.size - 1)
        beta = flat_bounds[jj]
        g = _window_mean(step, a, b, beta)
        ideal = 1.0 if d <= 0 else 0.0
        out[:, i] = np.where(valid, g - ideal, 0.0)
    return out.reshape(c, slots, ds.size), ds


def worst_leak(
    step: StepResponse, bounds: np.ndarray, win_a: np.ndarray, win_b: np.ndarray
) -> float:
    e, _ = leak_weights(step, bounds[:50], win_a[:50], win_b[:50])
    return float(np.abs(e).max()) if e.size else 0.0


def unmix(levels: np.ndarray, e: np.ndarray, ds: np.ndarray, contiguous: np.ndarray) -> np.ndarray:
    """Slot levels from window averages m = L + sum_d E_d (L_{k+d} - L_{k+d-1}).

    Across a gap the neighbouring cycle is unknown: its steps are taken as zero.
    """
    c, slots = levels.shape
    m = levels.ravel()
    # which flattened slots belong to a run of contiguous cycles: a step between slot q-1 and q
    # exists only inside a cycle or between contiguous cycles
    step_ok = np.ones(m.size, dtype=bool)
    first_of_cycle = np.arange(c) * slots
    step_ok[first_of_cycle] = contiguous
    step_ok[0] = False
    est = m.copy()
    for _ in range(ITERATIONS):
        delta = np.zeros_like(est)
        delta[1:] = est[1:] - est[:-1]
        delta[~step_ok] = 0.0
        corr = np.zeros_like(est)
        for i, d in enumerate(ds):
            j = np.arange(m.size) + d
            valid = (j >= 0) & (j < m.size)
            corr[valid] += e.reshape(-1, ds.size)[valid, i] * delta[j[valid]]
        est = m - corr
    return est.reshape(c, slots)
