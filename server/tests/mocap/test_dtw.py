"""Constrained DTW and the monotone warp it is smoothed into (accmocap.mocap.dtw)."""

from __future__ import annotations

import numpy as np
import pytest
from accmocap.mocap.dtw import banded_dtw, monotone_warp


def bumps(t: np.ndarray, centres: list[float]) -> np.ndarray:
    return sum(np.exp(-0.5 * ((t - c) / 0.06) ** 2) for c in centres)


def test_dtw_finds_a_known_shift_within_the_band() -> None:
    fs = 60.0
    t = np.arange(300) / fs
    centres = [1.0, 1.7, 2.5, 3.1, 4.2]
    measured = bumps(t, centres)
    synthesised = bumps(t, [c + 0.1 for c in centres])  # the animation's peaks 6 frames late
    offset = banded_dtw(measured, synthesised, band=12, anchors=[])
    at_peaks = offset[np.round(np.array(centres) * fs).astype(int)]
    assert at_peaks.tolist() == [6] * len(centres)


def test_anchors_are_hard() -> None:
    fs = 60.0
    t = np.arange(300) / fs
    measured = bumps(t, [1.0, 2.0, 3.0])
    synthesised = bumps(t, [1.1, 2.1, 3.1])
    offset = banded_dtw(measured, synthesised, band=12, anchors=[(120, -3)])
    assert offset[120] == -3  # against what the curves say (+6)
    assert offset[60] == 6 and offset[180] == 6
    with pytest.raises(ValueError, match="band"):
        banded_dtw(measured, synthesised, band=4, anchors=[(120, 9)])


def test_monotone_warp_is_strictly_increasing_and_holds_its_anchors() -> None:
    fs = 60.0
    t = np.arange(240) / fs
    rng = np.random.default_rng(1)
    raw = 2.0 * t + np.cumsum(rng.normal(scale=0.05, size=t.size))  # jittery, runs backwards
    raw[100:110] = raw[100]  # and stalls
    anchors = [(10, 0.5), (120, 4.0), (230, 9.0)]
    w = monotone_warp(t, raw, anchors, smooth_hz=2.0)
    inside = w[10:231]
    assert np.all(np.diff(inside) > 0)
    for r, s in anchors:
        assert w[r] == pytest.approx(s, abs=1e-12)
    assert np.all(w[:10] == 0.5) and np.all(w[230:] == 9.0)  # held outside
