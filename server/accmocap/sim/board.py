"""The board (DESIGN.md section 1): five sensors, a 555-clocked 16:1 multiplexer, the counter MSB.

- Clock: cycle rate = 60 Hz x (1 + clock_offset) x (1 + drift(t)), drift a sum of three slow
  sinusoids (periods around ``drift_period_s``) peaking at ``drift``; every slot edge jitters by
  ``jitter`` x a slot (rms). The recording starts at a random phase of the cycle.
- Slot k = 0..14: sensor k // 3, axis k % 3 (from shared/signal.json); slot 15: ``reference_volts``.
  The multiplexer shows the sensor value sampled at the middle of the slot.
- Sensor: V = zero_g + volts_per_g . ((I + diag(range_err) + cross) a + offset_g), zero_g
  half the supply unless ``zero_g_volts`` is set; volts per g ``sensor_volts_per_g``;
  plus noise, after a one-pole low-pass at ``sensor_bw_hz``, clipped at the rails.
- Right channel: the counter's MSB, 0 V in slots 0-7, ``supply_volts`` in 8-15.
  The defaults are the project's own board (shared/boards/accmocap-v1.json).

Voltages go to line level as (V - supply/2) x LINE_FS_PER_V x gain (full-scale units), so
the board's swing fills about half of full scale at gain 1.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import signal

from accmocap.signal import SIGNAL
from accmocap.sim import randomness
from accmocap.sim.motions import N_SENSORS, Motion

LINE_FS_PER_V = 0.3  # full scale per volt at gain 1: the sync's 3.3 V swing is ~1.0 FS p-p
SENSOR_GRID_HZ = 1920.0  # the sensors' analog output is computed on this grid, then interpolated
N_DRIFT_TERMS = 3

_SLOTS = SIGNAL.slots_per_cycle
# slot -> value column (sensor * 3 + axis), -1 for the reference slot
SLOT_COLUMN = np.full(_SLOTS, -1, dtype=int)
for _slot, (_s, _a) in enumerate(zip(SIGNAL.slot_sensor, SIGNAL.slot_axis)):
    SLOT_COLUMN[_slot] = 3 * _s + _a
SYNC_HIGH = np.arange(_SLOTS) >= SIGNAL.sync_high_from_slot


class Board:
    def __init__(self, params: dict[str, Any], motion: Motion, seed: int):
        self.p = params
        self.motion = motion
        self.seed = seed
        rng = randomness.generator(seed, randomness.STREAM_SENSOR_ERRORS)
        self.offset_g = rng.uniform(-1, 1, (N_SENSORS, 3)) * params["offset_err_g"]
        self.range_err = rng.uniform(-1, 1, (N_SENSORS, 3)) * params["range_err"]
        cross = rng.uniform(-1, 1, (N_SENSORS, 3, 3)) * params["cross_axis"]
        cross[:, np.arange(3), np.arange(3)] = 0.0
        self.M = np.eye(3)[None] + cross  # (5, 3, 3) a_measured = M a + offset
        self.M[:, np.arange(3), np.arange(3)] += self.range_err
        clk = randomness.generator(seed, randomness.STREAM_CLOCK)
        offset = params["clock_offset"]
        drawn = clk.uniform(-1, 1) * params["clock_offset_max"]
        self.clock_offset = float(drawn if offset is None else offset)
        self.cycle_hz = SIGNAL.nominal_cycle_hz * (1.0 + self.clock_offset)
        self.drift_amp = clk.uniform(0.5, 1.0, N_DRIFT_TERMS)
        self.drift_amp *= params["drift"] / self.drift_amp.sum()
        self.drift_w = 2 * np.pi / (params["drift_period_s"] * clk.uniform(0.5, 2.0, N_DRIFT_TERMS))
        self.drift_phase = clk.uniform(0, 2 * np.pi, N_DRIFT_TERMS)
        self.phase0_slots = float(clk.uniform(0, _SLOTS))
        self.v_mid = params["supply_volts"] / 2.0
        zero_g = params["zero_g_volts"]
        self.zero_g = self.v_mid if zero_g is None else float(zero_g)
        self.vpg = params["sensor_volts_per_g"]
        # sensor low-pass state on SENSOR_GRID_HZ
        bw = params["sensor_bw_hz"]
        if bw > 0:
            alpha = 1.0 - np.exp(-2 * np.pi * bw / SENSOR_GRID_HZ)
            self._lp = (np.array([alpha]), np.array([1.0, alpha - 1.0]))
        else:
            self._lp = None
        self._lp_zi: np.ndarray | None = None
        self._grid_next = None  # next grid index to filter
        self._grid_lo = 0
        self._grid_vals = np.zeros((0, 3 * N_SENSORS))

    # --- clock -----------------------------------------------------------------------------

    def phase_slots(self, t_s: np.ndarray) -> np.ndarray:
        """Slot count since t = 0 (plus the random start phase): slot edge n where it is n."""
        t = np.asarray(t_s, dtype=float)
        w, a, ph = self.drift_w, self.drift_amp, self.drift_phase
        integral = t + np.sum(
            (a / w)[None] * (np.cos(ph)[None] - np.cos(w[None] * t[..., None] + ph[None])), -1
        )
        return self.phase0_slots + _SLOTS * self.cycle_hz * integral

    def _rate_slots(self, t_s: np.ndarray) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        drift = np.sum(
            self.drift_amp[None]
            * np.sin(self.drift_w[None] * t[..., None] + self.drift_phase[None]),
            -1,
        )
        return _SLOTS * self.cycle_hz * (1.0 + drift)

    def edge_times(self, n: np.ndarray) -> np.ndarray:
        """Time of slot edge n (slot n begins there), jitter included."""
        n = np.asarray(n)
        t = (n - self.phase0_slots) / (_SLOTS * self.cycle_hz)
        for _ in range(4):  # Newton: the drift is small, this converges to 1e-15
            t = t - (self.phase_slots(t) - n) / self._rate_slots(t)
        jit = randomness.indexed_normal(
            self.seed, randomness.STREAM_EDGE_JITTER, int(n[0]), len(n)
        )[:, 0]
        return t + jit * self.p["jitter"] / (_SLOTS * self.cycle_hz)

    # --- sensors ---------------------------------------------------------------------------

    def _filtered_truth(self, t_s: np.ndarray) -> np.ndarray:
        """The sensors' low-passed specific force (g) at times t (increasing across calls)."""
        if self._lp is None:
            return self.motion.specific_force_g(t_s).reshape(len(t_s), -1)
        g_lo = int(np.floor(t_s.min() * SENSOR_GRID_HZ)) - 1
        g_hi = int(np.ceil(t_s.max() * SENSOR_GRID_HZ)) + 2
        if self._grid_next is None:
            self._grid_next = g_lo
            self._grid_lo = g_lo
        if g_hi > self._grid_next:
            idx = np.arange(self._grid_next, g_hi)
            x = self.motion.specific_force_g(idx / SENSOR_GRID_HZ).reshape(len(idx), -1)
            b, a = self._lp
            if self._lp_zi is None:
                self._lp_zi = signal.lfilter_zi(b, a)[:, None] * x[:1]
            y, self._lp_zi = signal.lfilter(b, a, x, axis=0, zi=self._lp_zi)
            self._grid_vals = np.concatenate([self._grid_vals, y])
            self._grid_next = g_hi
        keep_from = max(g_lo - self._grid_lo, 0)  # later calls never ask for earlier times
        self._grid_vals = self._grid_vals[keep_from:]
        self._grid_lo += keep_from
        pos = t_s * SENSOR_GRID_HZ - self._grid_lo
        i = np.clip(np.floor(pos).astype(int), 0, len(self._grid_vals) - 2)
        f = (pos - i)[:, None]
        return (1 - f) * self._grid_vals[i] + f * self._grid_vals[i + 1]

    def sensor_volts(self, accel_g: np.ndarray) -> np.ndarray:
        """(n, 15) specific force (g) -> (n, 15) sensor output volts, errors included."""
        a = accel_g.reshape(-1, N_SENSORS, 3)
        measured = np.einsum("sij,nsj->nsi", self.M, a) + self.offset_g[None]
        volts = self.zero_g + self.vpg * measured.reshape(len(a), -1)
        return volts

    # --- the multiplexer output ------------------------------------------------------------

    def render(self, t_s: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) volts, each sample the average over [t - dt/2, t + dt/2] (t increasing)."""
        a_t = t_s - 0.5 * dt_s
        b_t = t_s + 0.5 * dt_s
        n_lo = int(np.floor(self.phase_slots(np.array([a_t[0]]))[0])) - 2
        n_hi = int(np.ceil(self.phase_slots(np.array([b_t[-1]]))[0])) + 2
        n = np.arange(n_lo, n_hi + 1)
        edges = self.edge_times(n)
        slots = np.mod(n[:-1], _SLOTS)
        mid = 0.5 * (edges[:-1] + edges[1:])
        truth = self._filtered_truth(mid)  # (N, 15)
        col = SLOT_COLUMN[slots]
        is_data = col >= 0
        v = np.full(len(slots), self.p["reference_volts"])
        data_idx = np.nonzero(is_data)[0]
        volts = self.sensor_volts(truth[data_idx])
        noise = randomness.indexed_normal(
            self.seed, randomness.STREAM_SENSOR_NOISE, n_lo, len(slots)
        )[:, 0]
        v_data = volts[np.arange(len(data_idx)), col[data_idx]]
        v_data = v_data + self.vpg * self.p["sensor_noise_g"] * noise[data_idx]
        v[data_idx] = np.clip(v_data, 0.0, self.p["supply_volts"])
        sync = np.where(SYNC_HIGH[slots], self.p["supply_volts"], 0.0)
        ia = np.searchsorted(edges, a_t, side="right") - 1
        ib = np.searchsorted(edges, b_t, side="right") - 1
        frac = np.where(ib > ia, (edges[np.minimum(ia + 1, len(edges) - 1)] - a_t) / dt_s, 1.0)
        left = frac * v[ia] + (1.0 - frac) * v[ib]
        right = frac * sync[ia] + (1.0 - frac) * sync[ib]
        return left, right

    def to_line_fs(self, volts: np.ndarray) -> np.ndarray:
        return (volts - self.v_mid) * (LINE_FS_PER_V * self.p["gain"])

    def describe(self) -> dict[str, Any]:
        return {
            "cycle_hz": self.cycle_hz,
            "clock_offset": self.clock_offset,
            "drift_peak": float(self.drift_amp.sum()),
            "drift_terms": [
                {"amplitude": float(a), "period_s": float(2 * np.pi / w), "phase_rad": float(p)}
                for a, w, p in zip(self.drift_amp, self.drift_w, self.drift_phase)
            ],
            "start_phase_slots": self.phase0_slots,
            "v_mid": self.v_mid,
            "v_ref": self.p["reference_volts"],
            "v_supply": self.p["supply_volts"],
            "zero_g_volts": self.zero_g,
            "volts_per_g": self.vpg,
            "line_fs_per_v": LINE_FS_PER_V * self.p["gain"],
            "offset_err_g": np.round(self.offset_g, 12).tolist(),
            "range_err": np.round(self.range_err, 12).tolist(),
            "sensor_matrix": np.round(self.M, 12).tolist(),
            "sensor_model": "V = zero_g_volts + volts_per_g * (sensor_matrix @ a + offset_err_g)",
        }
