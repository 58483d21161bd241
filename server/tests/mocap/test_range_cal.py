"""Range calibration from a sweep: |a| = 1 g afterwards, and a sweep that did not turn the
sensors through enough orientations is refused with a clear message (issue 3 item 5)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from accmocap.decode import decode_file
from accmocap.errors import UserError
from accmocap.mocap.range_cal import RangeCalibration, calibrate_range
from accmocap.sim.metrics import angle_error_deg, still_frame_mask, truth_at_frames
from decode.helpers import fixture


@pytest.fixture(scope="module")
def sweep():
    wav, _, _ = fixture("sweep_laptop_16k")
    return decode_file(wav)


@pytest.fixture(scope="module")
def static():
    wav, truth, meta = fixture("static_usb_48k")
    return decode_file(wav), truth, meta


def test_ellipsoid_brings_every_sensor_to_one_g(sweep):
    cal = calibrate_range(sweep)
    assert cal.method == "ellipsoid"
    for s in cal.sensors:
        assert s.residual_mean_g < 0.005
        assert s.residual_max_g < 0.03
        assert s.coverage > 0.9


def test_minmax_is_the_papers_method_and_coarser(sweep):
    ell = calibrate_range(sweep, "ellipsoid")
    mm = calibrate_range(sweep, "minmax")
    assert mm.method == "minmax"
    assert np.mean([s.residual_mean_g for s in mm.sensors]) > np.mean(
        [s.residual_mean_g for s in ell.sensors]
    )
    for s in mm.sensors:  # per-axis only: a diagonal matrix
        assert np.count_nonzero(s.matrix_g_per_fs - np.diag(np.diag(s.matrix_g_per_fs))) == 0


def test_calibration_from_one_board_reads_gravity_on_another_recording():
    # the same simulated board (fixture seeds differ, so make both here)
    import tempfile
    from pathlib import Path

    from accmocap.sim import simulate_to_wav

    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        simulate_to_wav(d / "sw.wav", None, motion="sweep", profile="mp3", duration_s=45, seed=21)
        meta = simulate_to_wav(
            d / "st.wav", d / "st.csv", motion="static", profile="mp3", duration_s=10, seed=21
        )
        cal = calibrate_range(decode_file(d / "sw.wav"))
        res = decode_file(d / "st.wav")
        tv = np.loadtxt(d / "st.csv", delimiter=",", skiprows=1)
    truth = truth_at_frames(tv[:, 0], tv[:, 1:], res.t_s, meta["cycle_hz"])
    still = still_frame_mask(res.t_s, meta["segments"], meta["cycle_hz"])
    a = cal.apply(res.values)[still]
    err = angle_error_deg(a, truth[still])
    assert err.mean() < 1.0 and err.max() < 2.5
    norm = np.linalg.norm(a.reshape(-1, 5, 3), axis=2)
    assert np.abs(norm - 1).max() < 0.03


def test_a_static_recording_is_refused_as_a_sweep(static):
    result, _, _ = static
    with pytest.raises(UserError, match="orientations"):
        calibrate_range(result)


def test_round_trip_through_json(sweep):
    cal = calibrate_range(sweep)
    again = RangeCalibration.from_dict(json.loads(json.dumps(cal.to_dict())))
    assert np.allclose(again.apply(sweep.values), cal.apply(sweep.values))


def test_a_broken_ranges_file_says_what_is_missing():
    with pytest.raises(UserError, match="sensors"):
        RangeCalibration.from_dict({"method": "ellipsoid"})
    with pytest.raises(UserError, match="offset_fs"):
        RangeCalibration.from_dict({"sensors": [{"matrix_g_per_fs": [[1]]}] * 5})
    with pytest.raises(UserError, match="board has 5"):
        RangeCalibration.from_dict({"sensors": []})
