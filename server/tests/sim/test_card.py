"""The sound card's impairments do what they say (DESIGN.md section 1, "the analog path")."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf
from accmocap.decode.paper import falling_edges
from accmocap.signal import SIGNAL
from accmocap.sim import simulate

L, R = SIGNAL.data_channel, SIGNAL.sync_channel


def _audio(profile="usb", duration_s=3.0, seed=4, **overrides):
    sim = simulate("static", profile, duration_s=duration_s, seed=seed, overrides=overrides)
    return sim, sim.audio()


def test_inverted_left_is_the_exact_negative_and_right_is_untouched():
    _, base = _audio()
    _, inv = _audio(invert_left=1)
    np.testing.assert_array_equal(inv[:, L], -base[:, L])
    np.testing.assert_array_equal(inv[:, R], base[:, R])
    _, inv_r = _audio(invert_right="true")
    np.testing.assert_array_equal(inv_r[:, R], -base[:, R])


def test_swap_exchanges_the_channels():
    _, base = _audio()
    _, sw = _audio(swap=1)
    np.testing.assert_array_equal(sw, base[:, ::-1])


def test_overdriven_gain_clips_at_full_scale():
    _, base = _audio()
    _, hot = _audio(gain=3.0)
    assert np.abs(base).max() < 0.9
    top = (1 << 23) - 1
    assert hot.max() == top / (1 << 23)
    assert hot.min() >= -1.0
    at_rail = np.mean(np.abs(hot[:, R]) >= top / (1 << 23))
    assert at_rail > 0.2  # the sync's flat tops are cut off


def test_drops_and_repeats_change_the_length_by_what_the_sidecar_says():
    _sim_base, base = _audio(duration_s=8.0)
    sim, faulty = _audio(duration_s=8.0, drop_rate_per_min=25, repeat_rate_per_min=25)
    meta = sim.metadata()
    runs = [e for e in meta["events"] if e["kind"] in ("drop", "repeat")]
    assert {e["kind"] for e in runs} == {"drop", "repeat"}
    change = sum(e["length_samples"] * (1 if e["kind"] == "repeat" else -1) for e in runs)
    assert len(faulty) == meta["n_samples"] == len(base) + change
    for e in runs:
        f, s, n = e["file_sample"], e["true_sample"], e["length_samples"]
        assert e["t_s"] == pytest.approx(s / sim.sample_rate)
        assert 20 <= n <= 400
        if e["kind"] == "drop":  # the file jumps from just before s to s + n
            np.testing.assert_array_equal(faulty[f - 10 : f], base[s - 10 : s])
            np.testing.assert_array_equal(faulty[f : f + 10], base[s + n : s + n + 10])
        else:  # the n samples before s come again
            np.testing.assert_array_equal(faulty[f : f + n], base[s - n : s])
            np.testing.assert_array_equal(faulty[f + n : f + n + 10], base[s : s + 10])


def test_a_pulled_cable_is_near_silent_and_the_coupling_transient_follows():
    sim, a = _audio("laptop", duration_s=6.0, silence_at_s=2.0, silence_s=1.0)
    fs = sim.sample_rate
    ev = [e for e in sim.metadata()["events"] if e["kind"] == "silence"]
    assert ev and ev[0]["file_sample"] == 2 * fs and ev[0]["length_samples"] == fs
    # the coupling's own transient dies away within the silence; then noise and 16-bit steps
    quiet = a[int(2.7 * fs) : int(2.98 * fs)]
    assert np.abs(quiet).max() < 1e-3
    # the board's own mean level (DC coupled), over the cycle right after the reconnection
    _, dc = _audio("laptop", duration_s=6.0, silence_at_s=2.0, silence_s=1.0, hp_hz=0, hp2_hz=0)
    cycle = int(fs / sim.board.cycle_hz)
    first = slice(int(3.0 * fs), int(3.0 * fs) + cycle)
    board_dc = dc[first, L].mean()
    assert abs(board_dc) > 0.01
    # the coupling passes the returning DC as a step that then decays (tau 32 ms and 80 ms)
    assert 0.4 < a[first, L].mean() / board_dc < 1.0
    settled = a[int(5.0 * fs) : int(5.0 * fs) + 20 * cycle, L].mean()
    assert abs(settled / board_dc) < 0.05


def test_first_order_coupling_droops_the_sync_with_its_time_constant():
    hp_hz = 5.0
    sim, a = _audio("ideal", duration_s=3.0, hp_hz=hp_hz, hp_order=1, jitter=0.0)
    fs = sim.sample_rate
    edges = falling_edges(a[:, R])
    half = np.diff(edges) / 2
    # within the high half (slots 8..15) a 1st-order high-pass decays as exp(-t / tau)
    t1 = edges[:-1] + half + 0.2 * half
    t2 = edges[:-1] + half + 0.8 * half
    ratio = a[np.round(t2).astype(int), R] / a[np.round(t1).astype(int), R]
    tau_s = (np.round(t2) - np.round(t1)) / fs / -np.log(ratio)
    assert np.median(tau_s) == pytest.approx(1 / (2 * np.pi * hp_hz), rel=0.01)


def test_dc_coupled_sync_is_flat():
    _, a = _audio("ideal", duration_s=2.0)
    levels = np.unique(a[:, R], return_counts=True)
    two = np.sort(levels[1])[-2:].sum()  # only the samples straddling an edge are in between
    assert two / len(a) > 0.99
    assert np.sort(np.abs(levels[0][np.argsort(levels[1])[-2:]])) == pytest.approx([0.495, 0.495])


def test_anti_aliasing_filter_rings_at_transitions_and_keeps_timing():
    _sim, usb = _audio("usb", duration_s=2.0, hp_hz=0.0, noise_dbfs="off")
    _, ideal = _audio("ideal", duration_s=2.0)
    step = np.ptp(ideal[:, R])
    overshoot = usb[:, R].max() - ideal[:, R].max()
    assert overshoot > 0.03 * step  # Gibbs ringing of a steep linear-phase FIR
    # its delay is compensated: the same edges, to a fraction of a sample
    e_usb, e_ideal = falling_edges(usb[:, R]), falling_edges(ideal[:, R])
    assert len(e_usb) == len(e_ideal)
    assert np.abs(e_usb - e_ideal).max() < 0.25


def test_sample_rate_conversion_keeps_the_timing():
    sim, src = _audio("mp3", duration_s=3.0, noise_dbfs="off", hp_hz=0.0)
    _, direct = _audio("mp3", duration_s=3.0, noise_dbfs="off", hp_hz=0.0, src_from_hz=0)
    assert sim.sample_rate == 22050 and sim.card_rate == 44100
    assert len(src) == len(direct) == 3 * 22050
    e_src, e_direct = falling_edges(src[:, R]), falling_edges(direct[:, R])
    assert len(e_src) == len(e_direct)
    assert np.abs(e_src - e_direct).max() < 0.25


def test_noise_floor_matches_noise_dbfs():
    sim, a = _audio("usb", duration_s=3.0, silence_at_s=0.5, silence_s=2.0, noise_dbfs=-80.0)
    fs = sim.sample_rate
    quiet = a[int(1.0 * fs) : int(2.4 * fs)]
    rms_db = 20 * np.log10(np.sqrt(np.mean(quiet**2)))
    assert rms_db == pytest.approx(-80.0, abs=0.3)


def test_encoding_sets_the_wav_format_and_quantises(tmp_path):
    for encoding, step in (("PCM_16", 2.0**-15), ("PCM_24", 2.0**-23)):
        sim = simulate("static", "laptop", 1.0, 1, {"encoding": encoding})
        path = tmp_path / f"{encoding}.wav"
        sim.write(path)
        info = sf.info(str(path))
        assert info.subtype == encoding and info.samplerate == 44100 and info.channels == 2
        data, _ = sf.read(str(path), always_2d=True)
        np.testing.assert_array_equal(data, sim.audio())
        assert np.all(np.round(data / step) * step == data)
    sim = simulate("static", "ideal", 1.0, 1)
    sim.write(tmp_path / "f.wav")
    assert sf.info(str(tmp_path / "f.wav")).subtype == "FLOAT"


def test_coupling_filters_have_the_configured_corner_order_and_q():
    from accmocap.sim.card import AnalogHighPass, DigitalHighPass
    from scipy import signal

    fs = 192000.0

    def gain_db(sos, f_hz):
        _, h = signal.sosfreqz(sos, worN=[f_hz], fs=fs)
        return 20 * np.log10(np.abs(h[0]))

    first = AnalogHighPass(5.0, 1, 0.7071, fs).sos
    assert gain_db(first, 5.0) == pytest.approx(-3.01, abs=0.02)
    assert gain_db(first, 0.5) == pytest.approx(-20.04, abs=0.1)  # 20 dB per decade
    butter = AnalogHighPass(12.0, 2, 0.7071, fs).sos
    assert gain_db(butter, 12.0) == pytest.approx(-3.01, abs=0.02)
    assert gain_db(butter, 1.2) == pytest.approx(-40.0, abs=0.1)  # 40 dB per decade
    peaky = AnalogHighPass(12.0, 2, 2.0, fs).sos
    assert gain_db(peaky, 12.0) == pytest.approx(20 * np.log10(2.0), abs=0.05)  # |H| = Q there
    dc_blocker = DigitalHighPass(2.0, 44100.0).sos
    _, h = signal.sosfreqz(dc_blocker, worN=[2.0], fs=44100.0)
    assert 20 * np.log10(abs(h[0])) == pytest.approx(-3.01, abs=0.05)


def test_second_order_coupling_bends_the_sync_tops_more_than_first_order():
    # same corner: after each edge the 2nd order starts higher (the step passes at once) and
    # falls faster by the end of the half cycle: the curvature that tells the order apart
    _, first = _audio("ideal", duration_s=2.0, hp_hz=20.0, hp_order=1)
    _, second = _audio("ideal", duration_s=2.0, hp_hz=20.0, hp_order=2)
    edges = falling_edges(first[:, R])
    half = np.diff(edges) / 2

    def level(a, f):
        return np.median(a[np.round(edges[:-1] + half + f * half).astype(int), R])

    assert level(second, 0.05) > level(first, 0.05) + 0.05
    assert level(second, 0.95) < level(first, 0.95) - 0.05
    # 1st order at 20 Hz: over 0.9 of a half cycle the top decays by exp(-0.9 T/2 / tau)
    tau_s = 1 / (2 * np.pi * 20.0)
    want = np.exp(-0.9 * np.median(half) / 48000 / tau_s)
    assert level(first, 0.95) / level(first, 0.05) == pytest.approx(want, rel=0.02)
