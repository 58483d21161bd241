"""Streaming in blocks: the frames do not depend on the block size, progress is reported, and
memory does not grow with the recording (issue 3 item 4)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import soundfile as sf
from accmocap.decode import decode_array, decode_file, stream

from .helpers import fixture


def test_block_size_does_not_change_the_frames(monkeypatch):
    wav, _, _ = fixture("faults_laptop_44k")
    audio, fs = sf.read(wav, dtype="float32")
    ref = decode_array(audio, fs)
    for block_s in (0.37, 1.3, 100.0):
        monkeypatch.setattr(stream, "BLOCK_S", block_s)
        other = decode_array(audio, fs)
        assert len(other) == len(ref)
        assert np.array_equal(other.flags, ref.flags)
        assert np.abs(other.t_s - ref.t_s).max() < 1e-9
        assert np.abs(other.values - ref.values).max() < 1e-6


def test_file_and_array_decoding_agree():
    wav, _, _ = fixture("static_mp3_22k")
    audio, fs = sf.read(wav, dtype="float32")
    a, b = decode_file(wav), decode_array(audio, fs)
    assert len(a) == len(b) and np.abs(a.values - b.values).max() < 1e-9


def test_progress_rises_to_one(monkeypatch):
    monkeypatch.setattr(stream, "BLOCK_S", 0.5)
    seen: list[float] = []
    wav, _, _ = fixture("static_usb_48k")
    decode_file(wav, progress=seen.append)
    assert len(seen) >= 6
    assert all(b >= a for a, b in itertools.pairwise(seen))
    assert seen[-1] == 1.0


def test_frame_times_are_the_cycles_falling_edges():
    wav, _, meta = fixture("static_ideal_48k")
    result = decode_file(wav)
    period = np.diff(result.t_s)
    # one frame per cycle, at the measured (not the nominal) rate
    assert np.median(1.0 / period) == pytest.approx(result.report["cycle_hz"], rel=1e-4)
    assert abs(result.report["cycle_hz"] - meta["cycle_hz"]) < 0.01 * meta["cycle_hz"]


def test_a_gap_just_after_a_block_boundary_keeps_its_length(monkeypatch):
    # blocks so short that gaps fall at their edges: the reported gaps do not change
    wav, _, _ = fixture("faults_laptop_44k")
    audio, fs = sf.read(wav, dtype="float32")
    ref = [(g["t_s"], g["missing_s"]) for g in decode_array(audio, fs).report["gaps"]]
    for block_s in (0.05, 0.11, 0.29):
        monkeypatch.setattr(stream, "BLOCK_S", block_s)
        got = [(g["t_s"], g["missing_s"]) for g in decode_array(audio, fs).report["gaps"]]
        assert got == ref
        assert all(m > 0 for _, m in got)


def test_recycled_block_buffers_give_the_same_frames(monkeypatch):
    """The cutter writes a new block into the buffers of one it is done with (no fresh memory,
    no page faults); the frames are those of fresh buffers."""
    from accmocap.decode import restore

    wav, _, _ = fixture("faults_laptop_44k")
    monkeypatch.setattr(stream, "BLOCK_S", 0.5)
    recycled = decode_file(wav)
    seen: list[np.ndarray] = []  # held, so that two distinct buffers never share an id
    prepare = restore.BlockRestorer.prepare

    def spy(self, *args, **kwargs):
        ready = prepare(self, *args, **kwargs)
        seen.append(ready.x)
        return ready

    monkeypatch.setattr(restore.BlockRestorer, "prepare", spy)
    # counted with the blocks prepared in turn on this thread: with the read-ahead thread, how
    # many find a spare depends on which thread runs first (7 fresh of 13 once, on a loaded CI
    # machine); in turn, every block but the first two (and the last, shorter) finds one
    monkeypatch.setattr(
        stream,
        "_read_ahead",
        lambda wav, block, prepare, as_stored=False: (
            prepare(c) for c in wav.chunks(block, as_stored)
        ),
    )
    decode_file(wav)
    assert len(seen) > 10
    assert len({id(x) for x in seen}) <= 3  # the first two blocks' buffers, and the last's
    monkeypatch.setattr(restore.BlockRestorer, "recycle", lambda self, done: None)
    fresh = decode_file(wav)
    assert np.array_equal(recycled.t_s, fresh.t_s) and np.array_equal(recycled.flags, fresh.flags)
    assert np.array_equal(recycled.values, fresh.values, equal_nan=True)
