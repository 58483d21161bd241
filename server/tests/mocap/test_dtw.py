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


def test_dtw_warp_reaches_the_clip_end_by_the_bound() -> None:
    from accmocap.mocap.dtw import dtw_warp_from_curves

    fs, S = 60.0, 8.0
    t = np.arange(360) / fs
    centres = [0.7, 1.6, 2.4, 3.5, 4.3, 5.6, 6.4, 7.3]
    truth = np.clip(2 * (t - 1), 0, S)
    guess = np.clip(2 * (t - 1.1), 0, S)

    def shown(s: np.ndarray) -> np.ndarray:
        return bumps(s, centres)

    free_t, _, _ = dtw_warp_from_curves(t, shown(truth), shown(guess), guess, S, [], 0.3)
    bound = free_t[-1] - 0.15
    kt, ks, _ = dtw_warp_from_curves(
        t, shown(truth), shown(guess), guess, S, [], 0.3, resynthesise=shown, latest_end_s=bound
    )
    assert kt[-1] <= bound + 0.5 / fs and ks[-1] == S
    assert np.all(np.diff(kt) > 0) and np.all(np.diff(ks) > 0)


def test_polished_warp_beats_the_plain_passes_on_a_drifting_eased_take() -> None:
    """The command line's dtw (dtw_polish: envelope warp, passes, polish, ends) against the plain
    passes (dtw_warp_from_curves), from the same curves: the page now gets the former."""
    from accmocap.mocap.dtw import dtw_warp_from_curves
    from accmocap.mocap.dtw_polish import polished_warp_from_curves, soft_clip

    fs, S, pace = 59.7, 6.0, 1.5
    t = np.arange(330) / fs
    clip_t = np.arange(181) / 30.0
    clip = [bumps(clip_t, [0.6, 1.5, 2.2, 3.3, 4.1, 5.2]), bumps(clip_t, [1.0, 1.9, 2.8, 3.7])]

    def shown(s: np.ndarray) -> np.ndarray:  # the clip's curves, scaled by the speed squared
        speed2 = (np.gradient(s, t) / pace) ** 2
        return np.column_stack([2.0 * np.interp(s, clip_t, ch) * speed2 for ch in clip])

    u = np.clip((t - 0.5) / 4.0, 0.0, 1.0)
    truth = S * (u + 0.12 * np.sin(2 * np.pi * u) / (2 * np.pi))
    measured = shown(truth) + 0.01 * np.random.default_rng(3).normal(size=(len(t), 2))
    start = np.clip((t - 0.6) / 3.7 * S, 0.0, S)

    def clipped(s: np.ndarray) -> np.ndarray:
        return soft_clip(shown(s))

    kt, ks, _ = dtw_warp_from_curves(
        t, soft_clip(measured), clipped(start), start, S, [], 0.6, resynthesise=clipped
    )
    pt, ps, _ = polished_warp_from_curves(t, measured, start, S, [], shown)
    inside = (t > 0.6) & (t < 4.4)
    plain_err = np.abs(np.interp(t, kt, ks) - truth)[inside].mean()
    polished_err = np.abs(np.interp(t, pt, ps) - truth)[inside].mean()
    assert polished_err < 0.5 * plain_err
    assert np.all(np.diff(pt) > 0) and np.all(np.diff(ps) > 0) and ps[0] == 0 and ps[-1] == S


def test_a_bridge_leaves_a_warp_that_ran_ahead_and_stalled(monkeypatch) -> None:
    """Started from the truth run 0.5 s ahead about 2.5 s and stalled after (what saturated
    sensors led the passes into on the bench's pirouette), the polish alone stays there; a
    straight bridge at the neighbours' pace, polished where it lies, finds the truth."""
    import accmocap.mocap.dtw_polish as dp

    fs, S, pace = 59.7, 6.0, 1.5
    t = np.arange(330) / fs
    clip_t = np.arange(181) / 30.0
    clip = [bumps(clip_t, [0.6, 1.5, 2.2, 3.3, 4.1, 5.2]), bumps(clip_t, [1.0, 1.9, 2.8, 3.7])]

    def shown(s: np.ndarray) -> np.ndarray:
        speed2 = (np.gradient(s, t) / pace) ** 2
        return np.column_stack([2.0 * np.interp(s, clip_t, ch) * speed2 for ch in clip])

    u = np.clip((t - 0.5) / 4.0, 0.0, 1.0)
    truth = S * (u + 0.12 * np.sin(2 * np.pi * u) / (2 * np.pi))
    measured = shown(truth) + 0.01 * np.random.default_rng(3).normal(size=(len(t), 2))
    ahead = 0.5 * np.exp(-0.5 * ((t - 2.5) / 0.25) ** 2)
    stalled = np.maximum.accumulate(np.clip(np.interp(t + ahead, t, truth), 0.0, S))
    inside = (t > 0.6) & (t < 4.4)

    def worst_error() -> float:
        kt, ks, _ = dp.polished_warp_from_curves(t, measured, stalled, S, [], shown)
        return float(np.abs(np.interp(t, kt, ks) - truth)[inside].max())

    bridged = worst_error()
    monkeypatch.setattr(dp, "BRIDGE_ROUNDS", 0)
    assert worst_error() > 0.3  # s of the clip: left in the stall without a bridge
    assert bridged < 0.05
