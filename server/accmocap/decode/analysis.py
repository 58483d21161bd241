"""What a recording is, learnt from its first seconds: channels, polarities, rate, coupling.

DESIGN.md section 1: channels may be swapped or inverted. The sync is the channel with half-wave
antisymmetry (x(t + T/2) = -x(t), which no linear path destroys). Its own shape cannot say which
edge starts slot 0 once it may be inverted; the reference slot can, being the one level that
never moves. The data channel's polarity follows from the board: its reference sits below the
sensors' zero-g level, so sensor slots minus the reference are positive on average.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from accmocap.decode.dc_restore import Coupling, InverseCoupling, fold_sync, identify_coupling
from accmocap.decode.errors import DecodeError
from accmocap.decode.ringing import (
    MAX_SAMPLES_PER_SLOT,
    MIN_LEAK,
    StepResponse,
    measure_step_response,
    worst_leak,
)
from accmocap.decode.slots import slot_levels, slot_windows
from accmocap.decode.sync import (
    MIN_SWING_FS,
    assemble_cycles,
    find_edges,
    fundamental_hz,
    half_wave_antisymmetry,
    slot_bounds,
    sync_swing,
)
from accmocap.signal import SIGNAL

ANALYSIS_S = 6.0  # seconds of audio the analysis looks at (some 360 cycles)
# ... in samples at most 6 s at 96 kHz, whatever rate a header claims (issue 11): memory stays
# bounded, and at 384 kHz that is still 1.5 s, some 90 cycles
MAX_ANALYSIS_SAMPLES = 576_000
CHANNELS_S = 1.5  # of which this much tells which channel is the sync
MIN_CYCLES = 20  # complete cycles the analysis needs
SILENT_RMS_FS = 1e-4  # both channels quieter than this (-80 dBFS): nothing is plugged in
SYNC_ANTISYMMETRY = -0.7  # a sync channel correlates with itself half a cycle later below this
REFERENCE_CONTRAST = 2.0  # how much better the chosen polarity must fit |a| = 1 than the next


@dataclass
class Analysis:
    sample_rate_hz: float
    sync_channel: int
    data_channel: int
    sync_sign: float  # +1, or -1 when the sync arrived inverted
    data_sign: float  # +1, or -1 when the multiplexer channel arrived inverted
    coupling: Coupling
    cycle_hz: float  # Hz, median over the analysed stretch
    sync_swing_fs: float  # full scale, size of one sync edge
    step: StepResponse | None = None  # the path's ringing, when it reaches the slot windows
    notes: list[str] = field(default_factory=list)

    @property
    def fs_per_cycle(self) -> float:
        return self.sample_rate_hz / self.cycle_hz

    @property
    def swapped(self) -> bool:
        return self.sync_channel != SIGNAL.sync_channel

    def to_report(self) -> dict[str, Any]:
        return {
            "sample_rate_hz": self.sample_rate_hz,
            "swapped_channels": self.swapped,
            "sync_channel": "left" if self.sync_channel == 0 else "right",
            "sync_polarity": "normal" if self.sync_sign > 0 else "inverted",
            "data_polarity": "normal" if self.data_sign > 0 else "inverted",
            "coupling": self.coupling.to_dict(),
            "sync_swing_fs": self.sync_swing_fs,
            "ringing_corrected": self.step is not None,
            "notes": list(self.notes),
        }


def _levels(sync: np.ndarray, data: np.ndarray, swing: float, coupling: Coupling, fs: float):
    fs_per_cycle_guess = fs / SIGNAL.nominal_cycle_hz
    edges = find_edges(sync, swing, max(2, int(0.25 * fs_per_cycle_guess / 2 * 0.8)))
    cycles, _, _ = assemble_cycles(edges)
    x = InverseCoupling(coupling, fs).process(data)
    levels, centers = slot_levels(x, slot_bounds(cycles))
    contiguous = np.zeros(cycles.fall.size, dtype=bool)
    contiguous[1:] = np.abs(cycles.fall[1:] - cycles.next_fall[:-1]) < 1.0
    return cycles, levels, centers, contiguous


def _sphere_misfit(
    levels: np.ndarray, centers: np.ndarray, ref_slot: int, sign: float, sync_half_swing_fs: float
) -> float:
    """How far the readings are from |a| = 1 g if ``ref_slot`` is the reference and the data
    channel has polarity ``sign``.

    The board fixes the scales (DESIGN.md section 1 and shared/signal.json): the MSB swings from
    0 V to the supply, a sensor gives sensor_volts_per_g, and zero g sits (zero_g - reference)
    above the reference. So with the sync's swing as the ruler every sensor's triple should have
    a length near 1 g (within its ~10 % errors) whatever the pose, still or moving slowly. With
    the wrong slot as reference, or the wrong polarity, it does not.
    """
    g_fs = SIGNAL.sensor_volts_per_g / (SIGNAL.supply_volts / 2) * sync_half_swing_fs
    zero_g = (SIGNAL.zero_g_volts - SIGNAL.reference_volts) / SIGNAL.sensor_volts_per_g
    t_ref, r = centers[:, ref_slot], levels[:, ref_slot]
    order = np.argsort(t_ref)
    base = np.interp(centers, t_ref[order], r[order])
    v = sign * (levels - base) / g_fs
    data = [k for k in range(levels.shape[1]) if k != ref_slot]
    a = v[:, data].reshape(levels.shape[0], SIGNAL.sensors, 3) - zero_g
    return float(np.median(np.abs(np.linalg.norm(a, axis=2) - 1.0)))


def analyse(audio: np.ndarray, fs: float) -> Analysis:
    """Learn the recording from a stretch of it, (n, 2) in full-scale units."""
    audio = np.asarray(audio, dtype=np.float64)
    rms = np.sqrt(np.mean(audio * audio, axis=0)) if audio.size else np.zeros(2)
    if np.all(rms < SILENT_RMS_FS):
        raise DecodeError(
            "the recording is silent on both channels: is the board switched on and plugged "
            "into the line-in (not the microphone input)?"
        )
    score = np.zeros(2)
    head = audio[: int(CHANNELS_S * fs)]
    for ch in range(2):
        f0 = fundamental_hz(head[:, ch], fs)
        if f0 is not None and rms[ch] >= SILENT_RMS_FS:
            score[ch] = half_wave_antisymmetry(head[:, ch], fs / f0 / 2)
    sync_ch = int(np.argmin(score))
    if score[sync_ch] > SYNC_ANTISYMMETRY:
        raise DecodeError("no sync signal on either channel: is the right-channel cable connected?")
    data_ch = 1 - sync_ch
    if rms[data_ch] < SILENT_RMS_FS:
        raise DecodeError(
            "the sync is there but the multiplexer's channel is silent: is the left-channel "
            "cable connected?"
        )
    sync = audio[:, sync_ch].copy()
    data = audio[:, data_ch]
    swing = sync_swing(sync)
    if swing < MIN_SWING_FS:
        raise DecodeError(
            "the sync signal is too weak to lock on: turn the line-in gain up or check the cable"
        )
    notes: list[str] = []
    if sync_ch != SIGNAL.sync_channel:
        notes.append("the channels arrived swapped (sync on the left); decoded as swapped")

    edges = find_edges(sync, swing, max(2, int(fs / SIGNAL.nominal_cycle_hz / 8 * 0.8)))
    cycles, _, _ = assemble_cycles(edges)
    if cycles.fall.size == 0:
        raise DecodeError("no sync signal on either channel: is the right-channel cable connected?")
    if cycles.fall.size < MIN_CYCLES:
        raise DecodeError(
            f"found only {cycles.fall.size} regular sync cycles in the first "
            f"{audio.shape[0] / fs:.0f} s: the sync is too irregular to lock on "
            "(a noisy cable, or a recorder that drops samples?)"
        )
    period = float(np.median(cycles.next_fall - cycles.fall))
    cycle_hz = fs / period
    lo, hi = (1 - 2 * SIGNAL.cycle_hz_tolerance), (1 + 2 * SIGNAL.cycle_hz_tolerance)
    if not (lo * SIGNAL.nominal_cycle_hz <= cycle_hz <= hi * SIGNAL.nominal_cycle_hz):
        raise DecodeError(
            f"the sync runs at {cycle_hz:.1f} Hz, far from the board's "
            f"{SIGNAL.nominal_cycle_hz:.0f} Hz: is the file's sample rate right?"
        )
    coupling = identify_coupling(fold_sync(sync, cycles), cycle_hz)

    # Which edge starts the cycle, and the data channel's polarity: of the four readings (sync
    # as it came or inverted, data as it came or inverted) the right one makes every sensor read
    # |a| = 1 g on the board's own scale.
    _, levels, centers, _contiguous = _levels(sync, data, swing, coupling, fs)
    ref = SIGNAL.reference_slot
    other = (ref + SIGNAL.slots_per_cycle // 2) % SIGNAL.slots_per_cycle
    half_swing = coupling.sync_amplitude_fs
    misfit = {
        (s_sync, s_data): _sphere_misfit(
            levels, centers, ref if s_sync > 0 else other, s_data, half_swing
        )
        for s_sync in (1.0, -1.0)
        for s_data in (1.0, -1.0)
    }
    ranked = sorted(misfit, key=misfit.get)
    sync_sign, data_sign = ranked[0]
    if misfit[ranked[1]] < REFERENCE_CONTRAST * misfit[ranked[0]]:
        notes.append(
            "the channels' polarity was hard to tell (readings far from 1 g either way: is the "
            "line-in gain the same on both channels?)"
        )
    if sync_sign < 0:
        notes.append("the sync arrived inverted; cycles start on its rising edges")
    if data_sign < 0:
        notes.append("the multiplexer channel arrived inverted; decoded as inverted")
    notes.append(f"|a| misfit on the board's scale: {misfit[ranked[0]]:.3f} g")
    # The anti-aliasing filter's ringing, from the restored sync (needed at low rates only).
    step = None
    if period / SIGNAL.slots_per_cycle < MAX_SAMPLES_PER_SLOT:
        restored_sync = InverseCoupling(coupling, fs).process(sync)
        cycles, _, _ = assemble_cycles(find_edges(sync, swing, max(2, int(period / 10))))
        half_width = int(min(48, 0.35 * period / 2))
        step = measure_step_response(restored_sync, cycles, half_width)
    if step is not None:
        bounds = slot_bounds(cycles)
        wa, wb = slot_windows(bounds)
        if worst_leak(step, bounds, wa, wb) < MIN_LEAK:
            step = None
    return Analysis(
        sample_rate_hz=fs,
        sync_channel=sync_ch,
        data_channel=data_ch,
        sync_sign=sync_sign,
        data_sign=data_sign,
        coupling=coupling,
        cycle_hz=cycle_hz,
        sync_swing_fs=swing,
        step=step,
        notes=notes,
    )


def analyse_file(wav) -> Analysis:
    """Analyse the first stretch of a recording that holds a sync (the cable may be plugged in
    late, so later stretches are tried in turn)."""
    fs = float(wav.samplerate)
    win = min(int(ANALYSIS_S * fs), MAX_ANALYSIS_SAMPLES)
    last: DecodeError | None = None
    start = 0
    while start < wav.frames:
        wav.seek(start)
        chunk = wav.read(win)
        if chunk.shape[0] < fs / SIGNAL.nominal_cycle_hz * (MIN_CYCLES + 2):
            if last is None:
                raise DecodeError(
                    f"{wav.name} is only {wav.frames / fs:.2f} s long: too short to decode "
                    "(record at least a second)"
                )
            break
        try:
            analysis = analyse(chunk, fs)
        except DecodeError as exc:
            last = exc
            start += win
            continue
        if start > 0:
            analysis.notes.append(f"no usable sync before {start / fs:.1f} s")
        return analysis
    assert last is not None
    raise last
