"""The C kernel and the scipy fallback are the same filter; the decoder gives the same frames
with either (a machine without a C compiler still decodes)."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf
from accmocap.decode import decode_file, restore
from accmocap.decode.dc_restore import Coupling

from .helpers import fixture


@pytest.mark.skipif(restore._kernels is None, reason="the C kernel is not built here")
@pytest.mark.parametrize("order", [0, 1, 2])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_kernel_equals_the_scipy_filter(order, sign):
    wav, _, _ = fixture("static_usb_48k")
    audio, fs = sf.read(wav, dtype="float32")
    c = Coupling(order, 12.0, 0.7071, 0.5, 0.0)
    fast = restore.BlockRestorer(c, fs, sign)
    slow = restore.BlockRestorer(c, fs, sign, use_kernel=False)
    assert fast.kernel and not slow.kernel
    blocks = range(0, audio.shape[0], 10_007)
    a = np.concatenate([fast.process(audio[i : i + 10_007], 0) for i in blocks])
    b = np.concatenate([slow.process(audio[i : i + 10_007], 0) for i in blocks])
    assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(b).max())


def test_decoding_without_the_kernel_gives_the_same_frames(monkeypatch):
    wav, _, _ = fixture("faults_laptop_44k")
    with_kernel = decode_file(wav)
    monkeypatch.setattr(restore, "_kernels", None)
    without = decode_file(wav)
    assert len(without) == len(with_kernel)
    assert np.array_equal(without.flags, with_kernel.flags)
    assert np.abs(without.values - with_kernel.values).max() < 1e-7
