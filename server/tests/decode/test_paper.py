"""The paper's simple decoder (accmocap.decode.paper): exact on a clean staircase, and the
issue's "done when": an ideal card decodes to its truth within 0.2 deg; a USB card does not."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf
from accmocap.decode.errors import DecodeError
from accmocap.decode.paper import decode_paper, decode_paper_file
from accmocap.signal import FLAG_CLIPPED, FLAG_GAP_BEFORE, SIGNAL
from accmocap.sim import metrics, simulate

SLOTS = SIGNAL.slots_per_cycle


def _staircase(levels: np.ndarray, slot_samples: int, start: int = 37) -> np.ndarray:
    """Cycles of given slot levels (n_cycles, 16), sync per the contract, a partial lead-in."""
    n_cycles = len(levels)
    data = np.repeat(levels.reshape(-1), slot_samples)
    sync_slot = np.where(np.arange(SLOTS) >= SIGNAL.sync_high_from_slot, 0.5, -0.5)
    sync = np.tile(np.repeat(sync_slot, slot_samples), n_cycles)
    audio = np.zeros((len(data), 2))
    audio[:, SIGNAL.data_channel] = data
    audio[:, SIGNAL.sync_channel] = sync
    lead = np.zeros((start, 2))
    lead[:, SIGNAL.sync_channel] = 0.5  # the recording starts in a high half
    return np.concatenate([lead, audio])


def _column_slot(col: int) -> int:
    return next(
        k
        for k in range(SIGNAL.data_slots)
        if 3 * SIGNAL.slot_sensor[k] + SIGNAL.slot_axis[k] == col
    )


def test_clean_staircase_decodes_exactly():
    rng = np.random.default_rng(1)
    levels = rng.uniform(-0.4, 0.4, (30, SLOTS))
    audio = _staircase(levels, slot_samples=50)
    r = decode_paper(audio, 48000)
    # every complete cycle but the last (which has no closing edge) is a frame
    assert len(r) == 29
    np.testing.assert_allclose(r.t_s, (37 + 800 * np.arange(29)) / 48000 - 0.5 / 48000, atol=1e-9)
    for col in range(SIGNAL.data_slots):
        want = levels[:29, _column_slot(col)] - levels[:29, SIGNAL.reference_slot]
        np.testing.assert_allclose(r.values[:, col], want, atol=1e-12)
    assert r.report["cycle_hz"] == pytest.approx(60.0)
    assert not r.flags.any()


def test_gaps_and_clipping_are_flagged():
    levels = np.zeros((20, SLOTS))
    levels[5, 3] = 1.0  # a clipped slot in cycle 5
    audio = _staircase(levels, slot_samples=50)
    audio = np.delete(audio, np.s_[37 + 800 * 10 + 100 : 37 + 800 * 10 + 300], axis=0)  # a drop
    r = decode_paper(audio, 48000)
    assert r.flags[5] & FLAG_CLIPPED and not r.flags[4] & FLAG_CLIPPED
    assert r.flags[10] & FLAG_GAP_BEFORE
    assert (r.flags & FLAG_GAP_BEFORE).sum() == 1


def test_no_sync_is_an_error_a_person_can_act_on():
    audio = np.zeros((48000, 2))
    audio[:, 0] = np.sin(np.arange(48000) / 10)
    with pytest.raises(DecodeError, match="right-channel cable"):
        decode_paper(audio, 48000)


def _still_errors(profile: str) -> np.ndarray:
    sim = simulate("static", profile, duration_s=15.0, seed=21)
    r = decode_paper(sim.audio(), sim.sample_rate)
    t, v = sim.truth()
    cycle_hz = 1.0 / np.gradient(r.t_s)
    truth = metrics.truth_at_frames(t, v, r.t_s, cycle_hz)
    still = metrics.still_frame_mask(r.t_s, sim.motion.segments, cycle_hz)
    assert still.sum() > 500
    fitted = metrics.per_axis_linear_fit(r.values[still], truth[still])
    return metrics.angle_error_deg(fitted, truth[still])


def test_ideal_card_decodes_to_the_truth_within_a_fifth_of_a_degree():
    err = _still_errors("ideal")
    assert err.mean() < 0.2 and err.max() < 0.2


def test_usb_card_breaks_the_simple_method():
    # DESIGN.md section 1: the 2nd-order coupling droops and leaks slots into each other
    err = _still_errors("usb")
    assert err.mean() > 1.0


def test_decode_paper_file_reads_a_wav(tmp_path):
    sim = simulate("static", "laptop", duration_s=2.0, seed=3)
    sim.write(tmp_path / "rec.wav")
    from_file = decode_paper_file(tmp_path / "rec.wav")
    in_memory = decode_paper(sim.audio(), sim.sample_rate)
    np.testing.assert_allclose(from_file.t_s, in_memory.t_s, atol=1e-9)
    np.testing.assert_allclose(from_file.values, in_memory.values, atol=1e-6)
    (tmp_path / "junk.wav").write_bytes(b"not audio")
    with pytest.raises(DecodeError, match="cannot read"):
        decode_paper_file(tmp_path / "junk.wav")
    sf.write(tmp_path / "mono.wav", np.zeros(1000), 8000)
    with pytest.raises(DecodeError, match="stereo"):
        decode_paper_file(tmp_path / "mono.wav")


def test_decode_paper_file_in_blocks_matches_one_pass(tmp_path):
    sim = simulate(
        "static",
        "laptop",
        duration_s=7.0,
        seed=5,
        overrides={"silence_at_s": 2.5, "silence_s": 1.0},
    )
    sim.write(tmp_path / "rec.wav")
    whole = decode_paper_file(tmp_path / "rec.wav", block_s=100.0)
    blocks = decode_paper_file(tmp_path / "rec.wav", block_s=2.0)
    # every frame outside the silence comes out once, at the same time, with the same values
    ok = (whole.t_s < 2.4) | (whole.t_s > 3.6)
    for t, v in zip(whole.t_s[ok], whole.values[ok]):
        i = np.argmin(np.abs(blocks.t_s - t))
        assert abs(blocks.t_s[i] - t) < 2e-5
        np.testing.assert_allclose(blocks.values[i], v, atol=2e-3)
    assert np.all(np.diff(blocks.t_s) > 0)
