"""The binary frames layout of shared/frames-binary.md, byte for byte."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from accmocap.api.frames_binary import decode_frames, encode_frames


@pytest.mark.parametrize("n", [0, 1, 3, 1000])
def test_layout_matches_the_spec(n):
    rng = np.random.default_rng(n)
    t = np.arange(n) / 60.0 + 0.0125
    values = rng.normal(size=(n, 15))
    flags = rng.integers(0, 16, n)
    body = encode_frames(t, values, flags, calibrated=True)
    magic, version, columns, count, header, options = struct.unpack_from("<4sHHIII", body)
    assert (magic, version, columns, count, header, options) == (b"AMFR", 1, 15, n, 32, 1)
    pad = (-4 * n * 15) % 8
    assert len(body) == 32 + 8 * n + 4 * n * 15 + pad + n
    np.testing.assert_array_equal(np.frombuffer(body, "<f8", n, 32), t)
    col3 = np.frombuffer(body, "<f4", n, 32 + 8 * n + 4 * n * 3)
    np.testing.assert_array_equal(col3, values[:, 3].astype(np.float32))
    np.testing.assert_array_equal(
        np.frombuffer(body, np.uint8, n, 32 + 8 * n + 60 * n + pad), flags
    )
    _t2, v2, _f2, calibrated = decode_frames(body)
    assert calibrated and v2.shape == (n, 15)
    np.testing.assert_allclose(v2, values, rtol=1e-6, atol=1e-7)
