"""Dropped and repeated samples, a pulled cable, clipping, a cut file: gaps are flagged where they
happened, slots are never shifted, and the decoder re-locks (DESIGN.md 1, issue 3)."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf
from accmocap.decode import decode_file
from accmocap.signal import FLAG_CLIPPED, FLAG_GAP_BEFORE

from .helpers import fixture, simulate, still_errors_deg


def test_every_fault_of_the_fixture_is_a_gap_and_no_frame_is_shifted():
    wav, truth, meta = fixture("faults_laptop_44k")
    result = decode_file(wav)
    gaps = np.array([g["t_s"] for g in result.report["gaps"]])
    events = meta["events"]
    fs = meta["sample_rate_hz"]
    (silence,) = [e for e in events if e["kind"] == "silence"]
    s0, s1 = silence["t_file_s"], silence["t_file_s"] + silence["length_samples"] / fs
    # a run dropped or repeated while the cable was out is part of that gap
    separate = [e for e in events if e["kind"] == "silence" or not s0 <= e["t_file_s"] <= s1]
    assert len(separate) >= 3
    for e in separate:
        # a gap is reported within two cycles after each drop, repeat and the silence's end
        t_end = s1 if e["kind"] == "silence" else e["t_file_s"]
        assert np.any((gaps >= e["t_file_s"]) & (gaps <= t_end + 2.5 / meta["cycle_hz"])), e
    # and no spurious ones
    assert len(gaps) <= len(separate)
    # a shifted slot would put another axis's reading here: tens of degrees
    err = still_errors_deg(result, truth, meta)
    assert err.max() < 1.0


@pytest.mark.parametrize("profile", ["usb", "lowrate"])
def test_drops_and_repeats_never_shift_slots(tmp_path, profile):
    wav, truth, meta = simulate(
        tmp_path,
        "d",
        motion="static",
        profile=profile,
        duration_s=10,
        seed=8,
        overrides={"drop_rate_per_min": 40, "repeat_rate_per_min": 40},
    )
    result = decode_file(wav)
    assert len(result.report["gaps"]) >= 0.8 * len(meta["events"])
    err, flags = still_errors_deg(result, truth, meta, with_flags=True)
    # a shifted slot would read another axis: tens of degrees
    assert err.max() < 5.0, err.max()
    assert err[flags == 0].max() < 1.0, err[flags == 0].max()
    assert np.median(err) < 0.3


def test_pulled_cable_relocks_within_two_cycles(tmp_path):
    wav, _, meta = simulate(
        tmp_path,
        "s",
        motion="static",
        profile="laptop",
        duration_s=6,
        seed=2,
        overrides={"silence_at_s": 2.0, "silence_s": 1.5},
    )
    result = decode_file(wav)
    cycle_s = 1.0 / meta["cycle_hz"]
    (gap,) = result.report["gaps"]
    # the first frame after the cable is back comes at most two cycles after it
    assert 3.5 <= gap["t_s"] <= 3.5 + 2.5 * cycle_s
    i = int(np.flatnonzero(result.flags & FLAG_GAP_BEFORE)[0])
    assert result.t_s[i] == pytest.approx(gap["t_s"], abs=1e-5)
    assert not np.any((result.t_s > 2.0 + cycle_s) & (result.t_s < 3.5 - cycle_s))


def test_clipped_cycles_are_flagged(tmp_path):
    wav, _, _ = simulate(
        tmp_path,
        "k",
        motion="static",
        profile="laptop",
        duration_s=4,
        seed=4,
        overrides={"gain": 2.5},
    )
    result = decode_file(wav)
    assert (result.flags & FLAG_CLIPPED).mean() > 0.5
    assert result.report["clipped_frames"] == int(((result.flags & FLAG_CLIPPED) > 0).sum())


def test_a_cut_file_decodes_what_it_holds_and_says_so(tmp_path):
    wav, _, _ = simulate(tmp_path, "t", motion="static", profile="usb", duration_s=5, seed=1)
    whole = decode_file(wav)
    data = wav.read_bytes()
    cut = tmp_path / "cut.wav"
    cut.write_bytes(data[: len(data) * 6 // 10])
    part = decode_file(cut)
    assert part.report["truncated"] is True
    assert whole.report["truncated"] is False
    assert 0.5 * len(whole) < len(part) < 0.7 * len(whole)
    n = len(part) - 3
    assert np.allclose(part.values[:n], whole.values[:n], atol=1e-5)


def test_sixteen_bit_and_float_files_agree(tmp_path):
    wav, _, _ = simulate(
        tmp_path,
        "f",
        motion="static",
        profile="usb",
        duration_s=3,
        seed=6,
        overrides={"encoding": "FLOAT"},
    )
    data, fs = sf.read(wav, dtype="float64")
    pcm = tmp_path / "pcm16.wav"
    sf.write(pcm, data, fs, subtype="PCM_16")
    a, b = decode_file(wav), decode_file(pcm)
    assert len(a) == len(b)
    assert np.abs(a.values - b.values).max() < 2e-4  # 16-bit quantisation, averaged
