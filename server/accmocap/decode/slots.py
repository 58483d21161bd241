"""Slot levels: the settled part of each slot averaged, then re-anchored on the reference slot.

DESIGN.md section 1: the anti-aliasing filter rings at every slot transition, so only the middle
of a slot is averaged; the inverse coupling integrates, so each cycle is re-anchored on the
reference levels of its neighbours (a line for first order, a parabola through three for
second).
"""

from __future__ import annotations

import numpy as np

from accmocap.decode.tuning import tuning
from accmocap.signal import SIGNAL

try:  # built by `pip install -e .` where a C compiler exists (setup.py); optional
    from accmocap.decode import _kernels
except ImportError:  # pragma: no cover - exercised on machines without a compiler
    _kernels = None

# The part of a slot that is averaged (fractions of the slot's length): the anti-aliasing
# filter is linear phase, so its ringing is symmetric about each transition.
SETTLE_FROM, SETTLE_TO = tuning("slots", "settle_from"), tuning("slots", "settle_to")


def slot_windows(bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Continuous sample windows [start, end) of the settled part of each slot, (c, 16) each."""
    start = bounds[:, :-1]
    length = bounds[:, 1:] - start
    return start + SETTLE_FROM * length, start + SETTLE_TO * length


def slot_levels(x: np.ndarray, bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean of ``x`` over each slot's settled window and the window's centre (samples).

    ``bounds`` are (c, 17) slot boundaries in samples of ``x`` (see sync.slot_bounds). Sample n
    stands for the interval [n - 1/2, n + 1/2); a window takes whole samples inside it and the
    covered fraction of the two at its ends, so the average does not jump by a sample as the
    555's timing slides past the sample grid.
    """
    if bounds.shape[0] == 0:
        return np.zeros((0, SIGNAL.slots_per_cycle)), np.zeros((0, SIGNAL.slots_per_cycle))
    a, b = slot_windows(bounds)
    first = np.ceil(a + 0.5).astype(np.int64)  # first sample wholly inside
    last = np.floor(b - 0.5).astype(np.int64)  # last sample wholly inside
    last = np.maximum(last, first - 1)
    idx = np.empty(a.size * 2, dtype=np.int64)
    idx[0::2] = first.ravel()
    idx[1::2] = (last + 1).ravel()
    n = x.size
    # reduceat needs every index inside the array; a window ending at the buffer's end has its
    # end index moved back onto the start of a later (discarded) gap segment
    inner = np.add.reduceat(x, np.minimum(idx, n - 1))[0::2].reshape(a.shape)
    at_end = (last + 1) >= n
    if at_end.any():
        inner[at_end] = [x[f : l + 1].sum() for f, l in zip(first[at_end], last[at_end])]
    inner = np.where(last >= first, inner, 0.0)
    w_left = np.clip((first - 0.5) - a, 0.0, 1.0)
    w_right = np.clip(b - (last + 0.5), 0.0, 1.0)
    left = x[np.clip(first - 1, 0, n - 1)]
    right = x[np.clip(last + 1, 0, n - 1)]
    total = inner + w_left * left + w_right * right
    return total / (b - a), 0.5 * (a + b)


def cycle_levels(
    x: np.ndarray | None, fall: np.ndarray, rise: np.ndarray, next_fall: np.ndarray
) -> tuple[np.ndarray | None, np.ndarray]:
    """slot_levels(x, sync.slot_bounds(cycles)) of whole cycles, in C where the kernel is built
    (to the bit: slot_levels is the reference); with x None only the centres."""
    c = fall.shape[0]
    fast = x is None or (x.dtype == np.float64 and x.flags.c_contiguous)
    if _kernels is None or not fast:
        from accmocap.decode.sync import Cycles, slot_bounds

        bounds = slot_bounds(Cycles(fall, rise, next_fall, np.zeros(c)))
        if x is None:
            a, b = slot_windows(bounds)
            return None, 0.5 * (a + b)
        return slot_levels(x, bounds)
    levels = np.empty((c, SIGNAL.slots_per_cycle)) if x is not None else np.zeros(0)
    centers = np.empty((c, SIGNAL.slots_per_cycle))
    _kernels.slot_levels(
        x if x is not None else np.zeros(0),
        np.ascontiguousarray(fall, dtype=np.float64),
        np.ascontiguousarray(rise, dtype=np.float64),
        np.ascontiguousarray(next_fall, dtype=np.float64),
        SETTLE_FROM,
        SETTLE_TO,
        levels,
        centers,
    )
    return (levels if x is not None else None), centers


def reanchor(
    levels: np.ndarray, centers: np.ndarray, contiguous: np.ndarray, order: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Data slots minus the reference baseline; which cycles could be anchored; and which were
    anchored on a line where the coupling wanted a parabola (re-locking after a gap).

    ``contiguous[i]`` says cycle i directly follows cycle i - 1. Cycle i's data slots lie between
    the reference of cycle i - 1 and its own, so a line through those two anchors it, exactly
    for a first-order coupling whose inverse leaves a constant and a slope-free drift; a
    second-order inverse also leaves a slope and a curvature, so then the parabola through the
    references of cycles i - 2, i - 1 and i. Causal, so the live decoder can do the same. A
    cycle with no neighbour before it cannot be anchored at all (the caller drops it). In C
    where the kernel is built (the numpy below is the reference, to the bit).
    """
    n = levels.shape[0]
    ref = SIGNAL.reference_slot
    data = [k for k in range(SIGNAL.slots_per_cycle) if k != ref]
    if n == 0:
        empty = np.zeros(0, dtype=bool)
        return np.zeros((0, len(data))), empty, empty
    if _kernels is not None and levels.shape[1] == SIGNAL.slots_per_cycle == 16:
        values = np.empty((n, len(data)))
        has_prev = np.empty(n, dtype=np.uint8)
        relocking = np.empty(n, dtype=np.uint8)
        _kernels.reanchor(
            np.ascontiguousarray(levels, dtype=np.float64),
            np.ascontiguousarray(centers, dtype=np.float64),
            np.ascontiguousarray(contiguous, dtype=np.uint8),
            int(order),
            ref,
            values,
            has_prev,
            relocking,
        )
        return values, has_prev.view(bool), relocking.view(bool)
    r = levels[:, ref]
    tr = centers[:, ref]
    t = centers[:, data]
    has_prev = np.zeros(n, dtype=bool)
    has_prev[1:] = contiguous[1:]
    has_prev2 = np.zeros(n, dtype=bool)
    has_prev2[2:] = contiguous[2:] & contiguous[1:-1]

    def back(a: np.ndarray, k: int) -> np.ndarray:
        out = a.copy()
        out[k:] = a[:-k]
        return out

    rc, tc = r[:, None], tr[:, None]
    rp, tp = back(r, 1)[:, None], back(tr, 1)[:, None]
    rq, tq = back(r, 2)[:, None], back(tr, 2)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        base = rp + (rc - rp) * (t - tp) / (tc - tp)
        if order == 2:
            # Lagrange parabola through the three references
            lq = (t - tp) * (t - tc) / ((tq - tp) * (tq - tc))
            lp = (t - tq) * (t - tc) / ((tp - tq) * (tp - tc))
            lc = (t - tq) * (t - tp) / ((tc - tq) * (tc - tp))
            par = rq * lq + rp * lp + rc * lc
            base = np.where(has_prev2[:, None], par, base)
    values = levels[:, data] - base
    values[~has_prev] = np.nan
    relocking = has_prev & ~has_prev2 if order == 2 else np.zeros(n, dtype=bool)
    return values, has_prev, relocking
