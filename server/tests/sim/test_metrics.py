"""The accuracy yardsticks (accmocap.sim.metrics) on cases with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from accmocap.signal import SIGNAL
from accmocap.sim import metrics


def test_per_axis_linear_fit_undoes_any_per_axis_gain_and_offset():
    rng = np.random.default_rng(0)
    truth = rng.uniform(-1, 1, (200, 15))
    gain, offset = rng.uniform(0.1, 2, 15), rng.uniform(-1, 1, 15)
    values = (truth - offset) / gain
    values[5] = np.nan  # a missing frame does not spoil the fit
    fitted = metrics.per_axis_linear_fit(values, truth)
    assert np.isnan(fitted[5]).all()
    np.testing.assert_allclose(np.delete(fitted, 5, 0), np.delete(truth, 5, 0), atol=1e-12)


def test_angle_error_deg_of_known_pairs():
    est = np.array([[1, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 2, 1, 0, 0]], dtype=float)
    tru = np.array([[0, 1, 0, 1, 1, 0, 0, 0, 1, 0, 0, -1, 1, 1e-7, 0]], dtype=float)
    err = metrics.angle_error_deg(est, tru)
    assert err.shape == (1, 5)
    np.testing.assert_allclose(err[0, :4], [90.0, 45.0, 0.0, 180.0], atol=1e-12)
    assert err[0, 4] == pytest.approx(np.degrees(1e-7), rel=1e-6)  # accurate when tiny


def test_truth_at_frames_samples_each_column_at_its_own_slot():
    t = np.linspace(0, 2, 2001)
    cols = np.arange(15)
    truth = t[:, None] * (cols + 1)[None, :]  # linear: interpolation is exact
    frames = np.array([0.5, 1.0])
    cycle_hz = 50.0
    got = metrics.truth_at_frames(t, truth, frames, cycle_hz)
    for c in cols:
        slot = next(
            k
            for k in range(SIGNAL.data_slots)
            if 3 * SIGNAL.slot_sensor[k] + SIGNAL.slot_axis[k] == c
        )
        want = (frames + (slot + 0.5) / SIGNAL.slots_per_cycle / cycle_hz) * (c + 1)
        np.testing.assert_allclose(got[:, c], want, atol=1e-12)
    # a per-frame rate works too
    got2 = metrics.truth_at_frames(t, truth, frames, np.array([50.0, 50.0]))
    np.testing.assert_allclose(got2, got)


def test_still_frame_mask_keeps_whole_cycles_inside_with_a_margin():
    segs = [
        {"kind": "still", "t0_s": 1.0, "t1_s": 2.0},
        {"kind": "moving", "t0_s": 2.0, "t1_s": 3.0},
    ]
    frames = np.array([0.9, 1.04, 1.06, 1.5, 1.93, 1.94, 2.5])
    mask = metrics.still_frame_mask(frames, segs, cycle_hz=60.0, margin_s=0.05)
    # 1.04 starts inside the margin; 1.94 ends at 1.957, past 2.0 - 0.05
    assert mask.tolist() == [False, False, True, True, True, False, False]


def test_file_to_true_time_undoes_drops_and_repeats():
    fs = 1000.0
    events = [
        {"kind": "drop", "file_sample": 100, "true_sample": 100, "length_samples": 50},
        {"kind": "repeat", "file_sample": 300, "true_sample": 350, "length_samples": 20},
    ]
    t_file = np.array([50, 150, 310, 400]) / fs
    np.testing.assert_allclose(
        metrics.file_to_true_time(t_file, events, fs) * fs, [50, 200, 340, 430]
    )
