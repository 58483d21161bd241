"""The board's signal (DESIGN.md section 1): clock, slot order, reference slot, sensor model."""

from __future__ import annotations

import numpy as np
import pytest
from accmocap.decode.paper import decode_paper, falling_edges
from accmocap.signal import SIGNAL
from accmocap.sim import metrics, simulate
from accmocap.sim.board import LINE_FS_PER_V
from accmocap.sim.motions import Motion


def _cycle_rates(audio: np.ndarray, rate: float) -> np.ndarray:
    edges = falling_edges(audio[:, SIGNAL.sync_channel])
    return rate / np.diff(edges)


def test_cycle_rate_measured_from_the_wav_follows_a_set_clock_offset():
    sim = simulate("static", "ideal", duration_s=6.0, seed=2, overrides={"clock_offset": 0.08})
    rates = _cycle_rates(sim.audio(), sim.sample_rate)
    nominal = SIGNAL.nominal_cycle_hz * 1.08
    assert sim.board.cycle_hz == pytest.approx(nominal)
    # the slow drift (+-1 % peak) is all that separates the measured rate from the offset
    assert np.all(np.abs(rates / nominal - 1) < 0.011)
    # per-cycle jitter is small: neighbouring cycles differ by well under 0.1 %
    assert np.std(np.diff(rates)) / nominal < 1e-3


def test_random_clock_offset_stays_within_five_percent_and_is_recorded():
    for seed in range(4):
        sim = simulate("static", "ideal", duration_s=2.0, seed=seed)
        rates = _cycle_rates(sim.audio(), sim.sample_rate)
        meta = sim.metadata()
        assert abs(meta["board"]["clock_offset"]) <= 0.05
        assert np.median(rates) == pytest.approx(meta["cycle_hz"], rel=0.011)
        assert abs(np.median(rates) / SIGNAL.nominal_cycle_hz - 1) < 0.061


def test_drift_wanders_the_cycle_rate_slowly():
    sim = simulate("static", "ideal", duration_s=40.0, seed=5, overrides={"drift": 0.01})
    t = np.linspace(0, 40, 401)
    rate = sim.board._rate_slots(t) / SIGNAL.slots_per_cycle
    wander = rate / sim.board.cycle_hz - 1
    assert 0.002 < np.ptp(wander) <= 0.02
    assert np.max(np.abs(np.diff(wander))) < 1e-3  # slow: under 0.1 % per 0.1 s


class _OneAxisKick(Motion):
    """Gravity straight down on every sensor's z; after t = 1 s one column gets +0.5 g more."""

    def __init__(self, column: int):
        super().__init__()
        self.column = column

    def specific_force_g(self, t_s):
        out = np.zeros((len(t_s), SIGNAL.sensors, 3))
        out[:, :, 2] = 1.0
        flat = out.reshape(len(t_s), -1)
        flat[np.asarray(t_s) > 1.0, self.column] += 0.5
        return out


def test_driving_one_sensor_axis_moves_exactly_its_slot():
    for column in range(SIGNAL.data_slots):
        sim = simulate("static", "ideal", duration_s=2.0, seed=3)
        sim.board.motion = _OneAxisKick(column)
        r = decode_paper(sim.audio(), sim.sample_rate)
        before = r.values[(r.t_s > 0.2) & (r.t_s < 0.9)].mean(axis=0)
        after = r.values[(r.t_s > 1.1) & (r.t_s < 1.9)].mean(axis=0)
        moved = np.abs(after - before)
        expected = 0.5 * sim.params["sensor_volts_per_g"] * LINE_FS_PER_V  # FS, before range error
        assert np.argmax(moved) == column
        assert moved[column] == pytest.approx(expected, rel=0.12)
        assert np.delete(moved, column).max() < 1e-3


def test_reference_slot_is_one_constant_level(ideal_static):
    sim, audio = ideal_static
    edges = falling_edges(audio[:, SIGNAL.sync_channel])
    slot = np.diff(edges) / SIGNAL.slots_per_cycle
    mid_ref = np.round(edges[:-1] + (SIGNAL.reference_slot + 0.5) * slot).astype(int)
    level = audio[mid_ref, SIGNAL.data_channel]
    expected = (sim.params["reference_volts"] - sim.params["supply_volts"] / 2) * LINE_FS_PER_V
    assert np.ptp(level) < 1e-6
    assert level.mean() == pytest.approx(expected, abs=1e-6)
    # and it is distinct from every sensor's zero-g level
    assert abs(expected) > 0.1


def test_slot_levels_follow_the_sensor_model_in_the_sidecar(ideal_static):
    sim, audio = ideal_static
    meta = sim.metadata()
    board = meta["board"]
    r = decode_paper(audio, sim.sample_rate)
    tt, tv = sim.truth()
    cycle = 1.0 / np.gradient(r.t_s)
    truth = metrics.truth_at_frames(tt, tv, r.t_s, cycle)
    still = metrics.still_frame_mask(r.t_s, meta["segments"], cycle)
    a = truth[still].reshape(-1, SIGNAL.sensors, 3)
    M = np.asarray(board["sensor_matrix"])
    measured = np.einsum("sij,nsj->nsi", M, a) + np.asarray(board["offset_err_g"])[None]
    v = board["zero_g_volts"] + board["volts_per_g"] * measured.reshape(len(a), -1)
    predicted = (v - board["v_ref"]) * board["line_fs_per_v"]
    noise_fs = sim.params["sensor_noise_g"] * board["volts_per_g"] * board["line_fs_per_v"]
    err = r.values[still] - predicted
    assert np.abs(err).max() < 6 * noise_fs
    assert still.sum() > 400
    # offset and range errors of about 10 % of g, random per axis
    assert 0.04 < np.abs(board["offset_err_g"]).max() <= 0.1
    assert 0.04 < np.abs(board["range_err"]).max() <= 0.1


def test_board_fills_about_half_of_full_scale(ideal_static):
    _, audio = ideal_static
    sync_pp = np.ptp(audio[:, SIGNAL.sync_channel])
    data_pp = np.ptp(audio[:, SIGNAL.data_channel])
    assert 0.8 < sync_pp < 1.2  # the 3.3 V square wave: ~ +-0.5 FS
    assert 0.3 < data_pp < 1.0
