"""What a recording is, learnt from its first seconds: channels, polarities, rate, coupling.

DESIGN.md section 1: channels may be swapped or inverted. The sync is the channel with half-wave
antisymmetry (x(t + T/2) = -x(t), which no linear path destroys). Its own shape cannot say which
edge starts slot 0 once it may be inverted; the reference slot can, being the one level that
never moves (start_edge.py). The data channel's polarity cannot be told from the signal alone
(a per-axis calibration cannot tell x from -x): it follows a board profile where one is given
and can tell (the reference above or below zero g), else the sync's polarity, since one codec path
inverts both channels or neither. No voltage of any board is assumed.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from accmocap.decode.dc_restore import Coupling, InverseCoupling, fold_sync, identify_coupling
from accmocap.decode.errors import DecodeError
from accmocap.decode.ringing import (
    MAX_SAMPLES_PER_SLOT,
    MIN_LEAK,
    StepResponse,
    leak_weights,
    measure_step_response,
    unmix,
    worst_leak,
)
from accmocap.decode.slots import slot_levels, slot_windows
from accmocap.decode.start_edge import StartEdge, decide, measure
from accmocap.decode.sync import (
    MIN_SWING_FS,
    assemble_cycles,
    find_edges,
    fundamental_hz,
    half_wave_antisymmetry,
    slot_bounds,
    sync_swing,
)
from accmocap.decode.tuning import tuning
from accmocap.signal import SIGNAL

if TYPE_CHECKING:  # pydantic only when a board profile is given (issue 9 item 8)
    from accmocap.board_profile import BoardProfile

ANALYSIS_S = tuning(
    "analysis", "analysis_s"
)  # seconds of audio the analysis looks at (some 360 cycles)
# ... in samples at most 6 s at 96 kHz, whatever rate a header claims (issue 11): memory stays
# bounded, and at 384 kHz that is still 1.5 s, some 90 cycles
MAX_ANALYSIS_SAMPLES = 576_000
CHANNELS_S = tuning("analysis", "channels_s")  # of which this much tells which channel is the sync
MIN_CYCLES = int(tuning("analysis", "min_cycles"))  # complete cycles the analysis needs
SILENT_RMS_FS = tuning(
    "analysis", "silent_rms_fs"
)  # both channels quieter than this (-80 dBFS): nothing is plugged in
SYNC_ANTISYMMETRY = tuning(
    "analysis", "sync_antisymmetry"
)  # a sync channel correlates with itself half a cycle later below this
# With a board profile: how much better the chosen reading must fit |a| = 1 than the next
PROFILE_CONTRAST = tuning("analysis", "profile_contrast")
# The profile's scale is searched within a factor of four either way of the sync's suggestion.
_SCALE_RANGE = tuning("analysis", "profile_scale_range")
PROFILE_SCALES = np.geomspace(
    1 / _SCALE_RANGE, _SCALE_RANGE, int(tuning("analysis", "profile_scale_steps"))
)
LATER_WINDOWS = int(
    tuning("analysis", "later_windows")
)  # stretches of a still take asked about its start edge, spread over it
STILL_MESSAGE = (
    "could not tell which sync edge starts the cycle (nothing moved and the sensors' noise does "
    "not stand out): move a limb for a second at the start of the take, or give the board's "
    "profile with --board"
)
STILL_WITH_BOARD_MESSAGE = (
    "could not tell which sync edge starts the cycle, not even with the board profile (nothing "
    "moved): move a limb for a second at the start of the take, and check the profile is this "
    "board's"
)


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
    start_edge: StartEdge | None = None  # how the start edge was told, and how surely
    data_polarity_from: str = "sync polarity"  # or "board profile"
    board: str | None = None  # the board profile's name, when one was given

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
            "data_polarity_from": self.data_polarity_from,
            "start_edge": self.start_edge.to_report() if self.start_edge else None,
            "board": self.board,
            "coupling": self.coupling.to_dict(),
            "sync_swing_fs": self.sync_swing_fs,
            "ringing_corrected": self.step is not None,
            "notes": list(self.notes),
        }


def _levels(
    sync: np.ndarray,
    data: np.ndarray,
    swing: float,
    coupling: Coupling,
    fs: float,
    step: StepResponse | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Restored data levels (c, 16) of the cycles cut on the sync's falling edges as it arrived,
    their window centres and which cycles follow the one before; ringing undone where measured
    (it is a property of the slot transitions, whatever the slots mean)."""
    fs_per_cycle_guess = fs / SIGNAL.nominal_cycle_hz
    edges = find_edges(sync, swing, max(2, int(0.25 * fs_per_cycle_guess / 2 * 0.8)))
    cycles, _, _ = assemble_cycles(edges)
    x = InverseCoupling(coupling, fs).process(data)
    bounds = slot_bounds(cycles)
    levels, centers = slot_levels(x, bounds)
    contiguous = np.zeros(cycles.fall.size, dtype=bool)
    contiguous[1:] = np.abs(cycles.fall[1:] - cycles.next_fall[:-1]) < 1.0
    if step is not None and levels.shape[0]:
        wa, wb = slot_windows(bounds)
        e, ds = leak_weights(step, bounds, wa, wb)
        levels = unmix(levels, e, ds, contiguous)
    return levels, centers, contiguous


def _profile_misfit(
    levels: np.ndarray,
    centers: np.ndarray,
    ref_slot: int,
    sign: float,
    board: BoardProfile,
    sync_half_swing_fs: float,
) -> float:
    """How far the readings are from |a| = 1 g if ``ref_slot`` is the reference and the data
    channel has polarity ``sign``, on the board profile's own scale.

    The profile gives where zero g sits relative to the reference, in g; the scale (full scale
    per g) is left free within a factor of four of what the sync's swing suggests, since sound
    cards put different gains on the two channels. With the wrong slot as reference, or the
    wrong polarity where the reference is off zero g, no scale makes every triple 1 g long.
    """
    g_fs = board.sensor_volts_per_g / (board.supply_volts / 2) * sync_half_swing_fs
    zero_g = board.reference_offset_g
    t_ref, r = centers[:, ref_slot], levels[:, ref_slot]
    order = np.argsort(t_ref)
    base = np.interp(centers, t_ref[order], r[order])
    v = sign * (levels - base)
    # slot 0 follows the reference: with the reference at position 7 (the sync inverted) the
    # slots run 8..15 then 0..6 of the rows cut on the received falling edges
    data = [(ref_slot + 1 + j) % SIGNAL.slots_per_cycle for j in range(SIGNAL.data_slots)]
    a = v[:, data].reshape(levels.shape[0], SIGNAL.sensors, 3)
    best = np.inf
    for scale in g_fs * PROFILE_SCALES:
        # each sensor's median over the cycles, averaged over the sensors: one still pose gives
        # five triples, and a wrong start edge may fit three of them by chance (measured on the
        # simulator's still takes: with the median of all five the wrong edge fitted up to 2.5
        # times better than the right one, with this mean never more than 1.2 times)
        per_sensor = np.median(np.abs(np.linalg.norm(a / scale - zero_g, axis=2) - 1.0), axis=0)
        best = min(best, float(per_sensor.mean()))
    return best


def analyse(
    audio: np.ndarray,
    fs: float,
    board: BoardProfile | None = None,
    later: Iterable[np.ndarray] | None = None,
) -> Analysis:
    """Learn the recording from a stretch of it, (n, 2) in full-scale units; ``later`` are
    further stretches of the take (asked only if this one is too still to tell the start edge),
    ``board`` an optional board profile."""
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
    # The anti-aliasing filter's ringing, from the restored sync (needed at low rates only).
    step = None
    if period / SIGNAL.slots_per_cycle < MAX_SAMPLES_PER_SLOT:
        restored_sync = InverseCoupling(coupling, fs).process(sync)
        ring_cycles, _, _ = assemble_cycles(find_edges(sync, swing, max(2, int(period / 10))))
        half_width = int(min(48, 0.35 * period / 2))
        step = measure_step_response(restored_sync, ring_cycles, half_width)
        if step is not None:
            bounds = slot_bounds(ring_cycles)
            wa, wb = slot_windows(bounds)
            if worst_leak(step, bounds, wa, wb) < MIN_LEAK:
                step = None

    # Which edge starts the cycle: the reference is the level that never moves (start_edge.py).
    # When the first seconds are too still to tell, later stretches of the take are asked.
    levels, centers, contiguous = _levels(sync, data, swing, coupling, fs, step)
    samples_per_slot = period / SIGNAL.slots_per_cycle
    evidence = measure(levels, centers, contiguous, samples_per_slot)
    edge = decide(evidence)
    for chunk in later or ():
        if edge.sync_sign is not None:
            break
        if chunk.shape[0] < fs / cycle_hz * (MIN_CYCLES + 2):
            continue
        more = _levels(chunk[:, sync_ch], chunk[:, data_ch], swing, coupling, fs, step)
        evidence = evidence.merge(measure(*more, samples_per_slot))
        edge = decide(evidence)
    half_swing = coupling.sync_amplitude_fs
    ref = SIGNAL.reference_slot
    other = (ref + SIGNAL.slots_per_cycle // 2) % SIGNAL.slots_per_cycle
    if edge.sync_sign is None and board is not None:
        misfit = {
            (s_sync, s_data): _profile_misfit(
                levels, centers, ref if s_sync > 0 else other, s_data, board, half_swing
            )
            for s_sync in (1.0, -1.0)
            for s_data in (1.0, -1.0)
        }
        best = min(misfit, key=misfit.get)
        rival = min(v for k, v in misfit.items() if k[0] != best[0])
        if rival >= PROFILE_CONTRAST * misfit[best]:
            edge = StartEdge(best[0], "board profile", edge.evidence)
    if edge.sync_sign is None:
        raise DecodeError(STILL_MESSAGE if board is None else STILL_WITH_BOARD_MESSAGE)
    sync_sign = edge.sync_sign

    # The data channel's polarity: from the board where it can tell (the reference above or
    # below zero g), else the sync's: one codec path inverts both channels or neither.
    data_sign, data_from = sync_sign, "sync polarity"
    if board is not None and board.tells_polarity:
        ref_slot = ref if sync_sign > 0 else other
        fit = {s: _profile_misfit(levels, centers, ref_slot, s, board, half_swing) for s in (1, -1)}
        best_sign = min(fit, key=fit.get)
        if fit[-best_sign] >= PROFILE_CONTRAST * fit[best_sign]:
            data_sign, data_from = float(best_sign), "board profile"
            notes.append(f"|a| misfit on the board profile's scale: {fit[best_sign]:.3f} g")
        else:
            notes.append(
                "the board profile did not tell the data polarity (readings far from 1 g either "
                "way: is it the profile of this board?); took the sync's"
            )
    if sync_sign < 0:
        notes.append("the sync arrived inverted; cycles start on its rising edges")
    if data_sign < 0:
        notes.append("the multiplexer channel arrived inverted; decoded as inverted")
    if data_from == "sync polarity":
        notes.append(
            "data polarity taken as the sync's (give the board profile with --board to decide "
            "it from the board)"
        )
    if edge.decided_by == "noise":
        notes.append(
            "the start edge was told from the sensors' noise alone (nothing moved): move a limb "
            "for a second at the start of the take to be sure"
        )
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
        start_edge=edge,
        data_polarity_from=data_from,
        board=board.name if board is not None else None,
    )


def _later_windows(wav: Any, start: int, win: int) -> Iterator[np.ndarray]:
    """A decimated pass over the rest of the take: up to LATER_WINDOWS windows spread evenly."""
    rest = wav.frames - start - win
    if rest <= 0:
        return
    step = max(win, rest // LATER_WINDOWS)
    for pos in range(start + win, wav.frames - win // 4, step):
        wav.seek(pos)
        yield wav.read(win)


def analyse_file(wav: Any, board: BoardProfile | None = None) -> Analysis:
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
            analysis = analyse(chunk, fs, board, _later_windows(wav, start, win))
        except DecodeError as exc:
            if str(exc) in (STILL_MESSAGE, STILL_WITH_BOARD_MESSAGE):
                raise  # the whole take was asked already
            last = exc
            start += win
            continue
        if start > 0:
            analysis.notes.append(f"no usable sync before {start / fs:.1f} s")
        return analysis
    assert last is not None
    raise last
