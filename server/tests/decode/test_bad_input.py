"""Bad recordings get one clear sentence a person can act on, never a traceback (issue 3 item 6)."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf
from accmocap.decode import DecodeError, decode_file


def write(path, data, fs=44100, subtype="PCM_16"):
    sf.write(path, data, fs, subtype=subtype)
    return path


def test_not_a_wav(tmp_path):
    p = tmp_path / "notes.wav"
    p.write_text("these are my notes, not audio\n" * 20)
    with pytest.raises(DecodeError, match="not an audio file"):
        decode_file(p)


def test_empty_file(tmp_path):
    p = tmp_path / "empty.wav"
    p.write_bytes(b"")
    with pytest.raises(DecodeError, match="empty"):
        decode_file(p)


def test_missing_file(tmp_path):
    with pytest.raises(DecodeError, match="no such file"):
        decode_file(tmp_path / "nothing.wav")


def test_mono(tmp_path):
    p = write(tmp_path / "mono.wav", np.zeros(44100))
    with pytest.raises(DecodeError, match="mono.*stereo"):
        decode_file(p)


def test_four_channels(tmp_path):
    p = write(tmp_path / "quad.wav", np.zeros((44100, 4)))
    with pytest.raises(DecodeError, match="4 channels"):
        decode_file(p)


def test_silence(tmp_path):
    p = write(tmp_path / "silence.wav", np.zeros((44100 * 3, 2)))
    with pytest.raises(DecodeError, match="silent.*line-in"):
        decode_file(p)


def test_no_sync(tmp_path):
    rng = np.random.default_rng(0)
    t = np.arange(44100 * 3) / 44100
    data = np.column_stack([0.3 * np.sin(2 * np.pi * 440 * t), 0.1 * rng.standard_normal(t.size)])
    p = write(tmp_path / "music.wav", data)
    with pytest.raises(DecodeError, match="no sync signal on either channel"):
        decode_file(p)


def test_too_short(tmp_path):
    p = write(tmp_path / "short.wav", np.zeros((2000, 2)) + 0.1)
    with pytest.raises(DecodeError, match="too short"):
        decode_file(p)


def test_wrong_sample_rate_header(tmp_path):
    # a 48 kHz recording whose header claims 16 kHz: the sync runs at a third of its rate
    from accmocap.sim import simulate_to_wav

    src = tmp_path / "src.wav"
    simulate_to_wav(src, None, motion="static", profile="usb", duration_s=3, seed=1)
    data, _ = sf.read(src)
    p = write(tmp_path / "mislabelled.wav", data, fs=16000)
    with pytest.raises(DecodeError, match="sample rate"):
        decode_file(p)


def test_sync_without_the_multiplexer(tmp_path):
    from accmocap.sim import simulate_to_wav

    src = tmp_path / "src.wav"
    simulate_to_wav(src, None, motion="static", profile="laptop", duration_s=3, seed=1)
    data, fs = sf.read(src)
    data[:, 0] = 0.0  # the left cable pulled out
    p = write(tmp_path / "no_left.wav", data, fs=fs)
    with pytest.raises(DecodeError, match="left-channel cable"):
        decode_file(p)
