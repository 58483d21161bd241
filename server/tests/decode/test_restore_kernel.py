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


@pytest.mark.parametrize("name", ["faults_laptop_44k", "static_lowrate_8k"])
def test_decoding_without_the_kernel_gives_the_same_frames(monkeypatch, tmp_path, name):
    """Without any C kernel (no compiler) the same frames and the same frames.csv; with the C
    restoration alone out too, the frames within the filters' rounding."""
    from accmocap.decode import dc_restore, result, slots, sync

    wav, _, _ = fixture(name)
    with_kernel = decode_file(wav)
    with_kernel.to_csv(tmp_path / "fast.csv")
    for module in (result, slots, sync):
        monkeypatch.setattr(module, "_kernels", None)
    numpy_cycles = decode_file(wav)  # the numpy per-cycle path and formatter: to the bit
    assert np.array_equal(numpy_cycles.t_s, with_kernel.t_s)
    assert np.array_equal(numpy_cycles.values, with_kernel.values, equal_nan=True)
    numpy_cycles.to_csv(tmp_path / "slow.csv")
    assert (tmp_path / "slow.csv").read_bytes() == (tmp_path / "fast.csv").read_bytes()
    monkeypatch.setattr(restore, "_kernels", None)
    monkeypatch.setattr(dc_restore, "_kernels", None)
    without = decode_file(wav)
    assert len(without) == len(with_kernel)
    assert np.array_equal(without.flags, with_kernel.flags)
    assert np.abs(without.values - with_kernel.values).max() < 1e-7


@pytest.mark.skipif(restore._kernels is None, reason="the C kernel is not built here")
@pytest.mark.parametrize("sync_sign", [1.0, -1.0])
def test_prepared_blocks_equal_numpy_passes(sync_sign):
    """One kernel call (restore, signed sync, peak) gives what the restoring kernel and numpy's
    passes give, to the bit, and a head joined in front lands where a concatenation puts it."""
    wav, _, _ = fixture("faults_laptop_44k")
    audio, fs = sf.read(wav, dtype="float32")
    c = Coupling(2, 8.0, 0.6, 0.5, 0.0)
    fused = restore.BlockRestorer(c, fs, -1.0)
    plain = restore.BlockRestorer(c, fs, -1.0)  # process(): inverse_coupling alone
    numpy_passes = restore.BlockRestorer(c, fs, -1.0, use_kernel=False)
    head_x, head_sync = np.arange(5.0), np.arange(5, dtype=np.float32)
    for i in range(0, audio.shape[0], 10_007):
        block = audio[i : i + 10_007]
        a = fused.prepare(block, 0, 1, sync_sign, room=8)
        b = numpy_passes.prepare(block, 0, 1, sync_sign, room=0)
        assert a.peak == b.peak == np.abs(block).max()
        assert np.array_equal(a.sync[8:], b.sync)
        assert np.array_equal(b.sync, sync_sign * block[:, 1])
        assert np.array_equal(a.x[8:], plain.process(block, 0))
        x, sync = a.join(head_x, head_sync)
        assert np.array_equal(x, np.concatenate([head_x, a.x[8:]]))
        assert np.array_equal(sync, np.concatenate([head_sync, a.sync[8:]]))
    long_head = np.arange(20.0)  # more than the room: joined by a copy
    x, _ = a.join(long_head, np.zeros(20, np.float32))
    assert np.array_equal(x, np.concatenate([long_head, a.x[8:]]))


@pytest.mark.skipif(restore._kernels is None, reason="the C kernel is not built here")
@pytest.mark.parametrize("sync_sign", [1.0, -1.0])
def test_a_16_bit_file_read_as_stored_prepares_to_the_same_bits(sync_sign):
    """A 16-bit file's int16 blocks give the float32 blocks' restored channel, sync and peak to the
    bit (the kernel's conversion is libsndfile's); without the kernel the same sync and peak."""
    from accmocap.decode.wav import to_float32

    wav, _, _ = fixture("faults_laptop_44k")
    assert sf.info(wav).subtype == "PCM_16"
    floats, fs = sf.read(wav, dtype="float32")
    shorts, _ = sf.read(wav, dtype="int16")
    full_scale = np.array([[-32768, 32767], [0, -1]], dtype=np.int16)  # the extremes convert too
    assert np.array_equal(to_float32(full_scale), full_scale / np.float32(32768))
    shorts = np.concatenate([shorts, full_scale])
    floats = np.concatenate([floats, to_float32(full_scale)])
    assert np.array_equal(to_float32(shorts[:-2]), sf.read(wav, dtype="float32")[0])
    c = Coupling(2, 8.0, 0.6, 0.5, 0.0)
    from_floats = restore.BlockRestorer(c, fs, -1.0)
    from_shorts = restore.BlockRestorer(c, fs, -1.0)
    no_kernel = restore.BlockRestorer(c, fs, -1.0, use_kernel=False)
    for i in range(0, floats.shape[0], 10_007):
        a = from_floats.prepare(floats[i : i + 10_007], 0, 1, sync_sign, room=4)
        b = from_shorts.prepare(shorts[i : i + 10_007], 0, 1, sync_sign, room=4)
        c_ = no_kernel.prepare(shorts[i : i + 10_007], 0, 1, sync_sign, room=4)
        assert a.peak == b.peak == c_.peak and b.peak.dtype == np.float32
        assert np.array_equal(a.x[4:], b.x[4:]) and np.array_equal(a.sync[4:], b.sync[4:])
        assert np.array_equal(c_.sync[4:], b.sync[4:])  # (its x: the scipy filter, as above)
    assert b.peak == 1.0  # the last block holds -32768


def test_a_16_bit_file_decodes_the_same_read_as_stored_or_as_floats(monkeypatch):
    from accmocap.decode import wav as wav_mod

    wav, _, _ = fixture("faults_laptop_44k")
    stored = decode_file(wav)
    monkeypatch.setattr(wav_mod.Recording, "pcm16", property(lambda self: False))
    floats = decode_file(wav)
    assert np.array_equal(stored.t_s, floats.t_s) and np.array_equal(stored.flags, floats.flags)
    assert np.array_equal(stored.values, floats.values, equal_nan=True)
