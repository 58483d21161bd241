"""Chain positions, smoothing and reliability (DESIGN.md section 2, items 4 and 5)."""

import numpy as np
import pytest
from accmocap.mocap import (
    chain_positions,
    frame_reliability,
    global_from_limb,
    lowpass_causal,
    lowpass_zero_phase,
    reliability,
)
from accmocap.mocap.smoothing import butter2_coefficients
from scipy import signal

ARM = {"parents": [-1, 0, 1], "length_m": [0.3, 0.27, 0.09], "offset_m": np.zeros((3, 3))}


def test_hanging_arm_ends_below_its_shoulder():
    R = global_from_limb(np.tile([1.0, 0, 0], (3, 1)))  # pose V: every bone down
    start, end = chain_positions(R, root_m=[0, -0.18, 1.5], **ARM)
    np.testing.assert_allclose(end[-1], [0, -0.18, 1.5 - 0.66], atol=1e-12)
    np.testing.assert_allclose(start[1:], end[:-1], atol=0)


def test_offsets_are_in_the_parents_frame_and_errors_do_not_accumulate():
    rng = np.random.default_rng(8)
    R = global_from_limb(rng.normal(size=(20, 2, 3)))
    start, end = chain_positions(
        R, parents=[-1, 0], length_m=[0.5, 0.3], offset_m=[[0, 0, 0], [0, -0.18, 0]]
    )
    np.testing.assert_allclose(start[:, 1], end[:, 0] + R[:, 0] @ [0, -0.18, 0], atol=1e-12)
    # each bone's length is kept whatever the orientation
    np.testing.assert_allclose(np.linalg.norm(end - start, axis=-1), [[0.5, 0.3]] * 20, atol=1e-12)


def test_coefficients_match_scipy_butterworth():
    b, a = butter2_coefficients(6.0, 60.0)
    b_ref, a_ref = signal.butter(2, 6.0 / 30.0)
    np.testing.assert_allclose(b, b_ref, atol=1e-12)
    np.testing.assert_allclose(a, a_ref, atol=1e-12)
    with pytest.raises(ValueError, match="frame rate above"):
        butter2_coefficients(40.0, 60.0)


def test_constant_passes_unchanged_and_no_start_up_transient():
    x = np.tile([0.2, -0.3, 0.93], (300, 1))
    np.testing.assert_allclose(lowpass_causal(x, 6.0, 60.0), x, atol=1e-12)
    np.testing.assert_allclose(lowpass_zero_phase(x, 6.0, 60.0), x, atol=1e-12)


def test_zero_phase_has_no_delay_and_causal_does():
    fs, f = 60.0, 1.0
    t = np.arange(600) / fs
    x = np.sin(2 * np.pi * f * t)
    zp = lowpass_zero_phase(x, 6.0, fs)
    ca = lowpass_causal(x, 6.0, fs)
    mid = slice(120, 480)
    lag = lambda y: np.argmax(np.correlate(y[mid], x[mid], "full")) - (len(x[mid]) - 1)
    assert lag(zp) == 0 and lag(ca) > 0
    assert np.max(np.abs(zp[mid] - x[mid])) < 0.02
    # 20 Hz is well into the stop band
    noise = np.sin(2 * np.pi * 20 * t)
    assert np.max(np.abs(lowpass_zero_phase(noise, 6.0, fs)[mid])) < 0.05


def test_reliability_from_the_magnitude():
    a = np.array([[0, 0, -1.0], [0, 0, -1.15], [0, 0.5, 0], [0, 0, -2.0], [0, 0, 0]])
    np.testing.assert_allclose(reliability(a), [1.0, 0.5, 0.0, 0.0, 0.0], atol=1e-12)
    frames = np.stack([a[:2], a[[0, 0]]])  # (2 frames, 2 sensors, 3)
    np.testing.assert_allclose(frame_reliability(frames), [0.5, 1.0], atol=1e-12)
