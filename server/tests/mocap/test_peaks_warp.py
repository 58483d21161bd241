"""Peaks, warps and pair proposals as a user of the peak timeline meets them."""

from __future__ import annotations

import numpy as np
import pytest
from accmocap.mocap.pairs import merge_pins, propose_pairs
from accmocap.mocap.peaks import (
    G_MPS2,
    PeakSettings,
    find_curve_peaks,
    point_accel_magnitude_mps2,
    point_specific_force_g,
    sensor_curve_g,
)
from accmocap.mocap.warp import linear_warp, smooth_warp, through_ends


def test_a_still_point_reads_one_g_and_a_falling_one_zero() -> None:
    fs = 60.0
    t = np.arange(30) / fs
    still = np.tile([0.1, 0.2, 1.0], (30, 1))
    falling = np.column_stack([t * 0, t * 0, 2.0 - 0.5 * G_MPS2 * t**2])
    assert np.allclose(point_specific_force_g(still, fs), 1.0)
    assert np.allclose(point_accel_magnitude_mps2(still, fs), 0.0)
    assert np.allclose(point_specific_force_g(falling, fs), 0.0, atol=1e-9)
    assert np.allclose(point_accel_magnitude_mps2(falling, fs), G_MPS2)


def test_sensor_curve_does_not_depend_on_the_mounting() -> None:
    rng = np.random.default_rng(3)
    a = rng.normal(size=(50, 3))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    assert np.allclose(sensor_curve_g(a), sensor_curve_g(a @ q.T))
    assert sensor_curve_g([[0, 0, -1.0]])[0] == pytest.approx(0.0)


def test_peaks_are_found_at_the_bumps_and_not_in_the_noise() -> None:
    rng = np.random.default_rng(4)
    fs = 60.0
    t = np.arange(600) / fs
    centres = [1.0, 2.5, 4.0, 5.5, 7.0, 8.5]
    x = sum(0.5 * np.exp(-0.5 * ((t - c) / 0.08) ** 2) for c in centres)
    x = x + 0.02 * rng.normal(size=t.size)
    pk = find_curve_peaks(x, fs)
    assert np.allclose(pk.t_s, centres, atol=1.5 / fs)
    assert pk.noise_floor == pytest.approx(0.02, rel=0.3)  # the motion inflates it a little
    assert find_curve_peaks(0.02 * rng.normal(size=600), fs).index.size == 0


def test_min_spacing_keeps_the_higher_of_two_close_peaks() -> None:
    fs = 60.0
    t = np.arange(240) / fs
    x = 0.3 * np.exp(-0.5 * ((t - 2.0) / 0.03) ** 2) + 0.6 * np.exp(-0.5 * ((t - 2.15) / 0.03) ** 2)
    wide = find_curve_peaks(x, fs, settings=PeakSettings(min_spacing_s=0.3))
    narrow = find_curve_peaks(x, fs, settings=PeakSettings(min_spacing_s=0.1))
    assert wide.t_s.tolist() == pytest.approx([2.15], abs=1 / fs)
    assert narrow.index.size == 2


def test_warps_pass_through_the_pairs_and_never_run_backwards() -> None:
    kt = [0.0, 1.0, 1.2, 4.0]
    ks = [0.0, 3.0, 3.1, 9.0]  # a sudden change of speed
    t = np.linspace(-1, 5, 2001)
    for warp in (linear_warp, smooth_warp):
        s = warp(kt, ks, t)
        assert np.all(np.diff(s) >= 0)
        assert warp(kt, ks, kt) == pytest.approx(ks)
        assert s[0] == 0.0 and s[-1] == 9.0  # ends held
    # the smooth warp has no jump in speed at a pair; the linear one does
    h = 1e-5
    lin = np.diff(linear_warp(kt, ks, [1.0 - h, 1.0, 1.0 + h])) / h
    smo = np.diff(smooth_warp(kt, ks, [1.0 - h, 1.0, 1.0 + h])) / h
    assert abs(lin[1] - lin[0]) > 1.0
    assert abs(smo[1] - smo[0]) < 1e-3


def test_a_warp_through_pairs_eases_in_and_out_as_the_dense_warp_does() -> None:
    # a performer easing in from rest and out to it (minimum jerk over the span 0.5-4.5 s);
    # pairs at 1.5, 2.5 and 3.5 s, exactly on that warp
    def eased(t):
        u = np.clip((np.asarray(t) - 0.5) / 4.0, 0, 1)
        return 10.0 * (10 * u**3 - 15 * u**4 + 6 * u**5)

    kt = [0.5, 1.5, 2.5, 3.5, 4.5]
    ks = eased(kt)
    dense_t = np.linspace(0.5, 4.5, 241)
    t = np.linspace(0.5, 4.5, 401)
    straight = np.abs(linear_warp(kt, ks, t) - eased(t)).max()
    ot, os_ = through_ends(kt, ks, dense_t, eased(dense_t))
    for warp in (linear_warp, smooth_warp):
        s = warp(ot, os_, t)
        assert np.all(np.diff(s) >= 0)
        assert warp(ot, os_, kt) == pytest.approx(ks)  # through every pair and both ends
        # from an end to its nearest pair the eased warp, not a straight line (0.36 s off)
        ends = (t < 1.5) | (t > 3.5)
        assert np.abs(s[ends] - eased(t[ends])).max() < 0.01 < straight
    # only the ends: the uniform stretch, whatever the dense warp says
    ot, os_ = through_ends([0.5, 4.5], [0.0, 10.0], dense_t, eased(dense_t))
    assert ot.tolist() == [0.5, 4.5] and os_.tolist() == [0.0, 10.0]


def test_crossing_pairs_are_refused() -> None:
    with pytest.raises(ValueError, match="cross"):
        linear_warp([0.0, 2.0, 1.0, 3.0], [0.0, 1.0, 2.0, 3.0], [1.5])


def test_proposed_pairs_match_shifted_peaks_and_skip_strays() -> None:
    take = np.arange(1.0, 10.0, 0.6)
    anim = np.sort(np.concatenate([take + 0.07, [3.31]]))  # one stray between two peaks
    pairs = propose_pairs(take, np.ones(take.size), anim, np.ones(anim.size), 0.2)
    matched_anim = [anim[j] for _, j in pairs]
    assert len(pairs) == take.size
    assert 3.31 not in matched_anim
    assert all(np.diff([i for i, _ in pairs]) > 0) and all(np.diff([j for _, j in pairs]) > 0)


def test_a_pin_overrides_the_proposals_it_would_cross() -> None:
    proposed = [(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)]
    merged = merge_pins(proposed, [(2.5, 1.8)], 0.1)
    assert merged == [(1.0, 1.0, False), (2.5, 1.8, True), (3.0, 3.0, False)]
