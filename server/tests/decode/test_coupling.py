"""The sound card's AC coupling is identified from the sync channel's droop (DESIGN.md 1)."""

from __future__ import annotations

import pytest
from accmocap.decode import decode_file

from .helpers import simulate


@pytest.mark.parametrize(
    "overrides,order,corner_hz,q",
    [
        ({"hp_hz": 0.0}, 0, None, None),
        ({"hp_hz": 5.0, "hp_order": 1}, 1, 5.0, None),
        ({"hp_hz": 20.0, "hp_order": 1}, 1, 20.0, None),
        ({"hp_hz": 20.0, "hp_order": 2, "hp_q": 0.7071}, 2, 20.0, 0.7071),
        ({"hp_hz": 12.0, "hp_order": 2, "hp_q": 1.0}, 2, 12.0, 1.0),
        # a 5 Hz capacitor and a 2 Hz digital blocker: one second-order section, corner
        # sqrt(5 * 2) Hz and Q sqrt(10) / 7
        ({"hp_hz": 5.0, "hp_order": 1, "hp2_hz": 2.0}, 2, 10**0.5, 10**0.5 / 7),
    ],
)
def test_coupling_corner_order_and_q_are_recovered(tmp_path, overrides, order, corner_hz, q):
    wav, _, _ = simulate(
        tmp_path, "c", motion="static", profile="usb", duration_s=4, seed=5, overrides=overrides
    )
    c = decode_file(wav).report["coupling"]
    assert c["order"] == order
    if corner_hz is not None:
        assert c["corner_hz"] == pytest.approx(corner_hz, rel=0.03)
    if q is not None:
        assert c["q"] == pytest.approx(q, rel=0.05)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("fs_hz", [8000, 22050, 44100, 48000, 96000, 384000])
def test_the_decoder_bilinear_is_scipys_to_the_bit(order, fs_hz):
    # the decoder does not import scipy.signal (0.5 s and 80 MB of every decode's start); its own
    # bilinear must give the very coefficients scipy's does, or the frames would change
    import numpy as np
    from accmocap.decode.dc_restore import analog_highpass, bilinear
    from scipy import signal

    for corner_hz in (0.05, 2.0, 9.7, 25.0, 60.0):
        for q in (0.3, 0.7071, 2.0):
            b, a = analog_highpass(order, corner_hz, q)
            ours, theirs = bilinear(b, a, fs_hz), signal.bilinear(b, a, fs=fs_hz)
            assert np.array_equal(ours[0], theirs[0]) and np.array_equal(ours[1], theirs[1])
