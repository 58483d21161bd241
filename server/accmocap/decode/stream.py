"""The batch decoder: learn the recording from its first seconds, then stream it in blocks.

1. Analysis (analysis.py): which channel is the sync, its polarity, the data channel's polarity,
   the cycle rate and the coupling.
2. Streaming (this file): every block is DC-restored, its sync edges found and its cycles cut into
   slot levels; a tail of samples carries a cycle across block boundaries. Memory is bounded by
   the block size plus the frames themselves.
3. Re-anchoring on the reference slot and the quality flags, over all cycles at the end.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from accmocap.decode.analysis import Analysis, analyse, analyse_file
from accmocap.decode.dc_restore import InverseCoupling
from accmocap.decode.errors import DecodeError
from accmocap.decode.result import DecodeResult
from accmocap.decode.ringing import leak_weights, unmix
from accmocap.decode.slots import reanchor, slot_levels, slot_windows
from accmocap.decode.sync import (
    EDGE_SPAN,
    WEAK_SWING_FS,
    Cycles,
    assemble_cycles,
    find_edges,
    slot_bounds,
)
from accmocap.decode.wav import open_wav
from accmocap.signal import FLAG_CLIPPED, FLAG_GAP_BEFORE, FLAG_NOT_LOCKED, FLAG_WEAK, SIGNAL

BLOCK_S = 8.0  # seconds of audio per block
CLIP_FS = 0.999  # |sample| at or above this counts as clipped (full scale 1.0)

Progress = Callable[[float], None]


class CycleCutter:
    """Feeds consecutive blocks; collects one row of slot levels per complete cycle."""

    def __init__(self, analysis: Analysis) -> None:
        self.a = analysis
        self.inverse = InverseCoupling(analysis.coupling, analysis.sample_rate_hz)
        self.period = analysis.fs_per_cycle  # samples
        self.min_sep = max(2, int(0.25 * self.period / 2))
        self.margin = 4 * EDGE_SPAN + 4
        self.offset = 0  # global sample index of the buffer's first sample
        self.sync = np.zeros(0)
        self.x = np.zeros(0)
        self.clip = np.zeros(0, dtype=bool)
        self.last_fall = -np.inf  # global position of the last cycle taken
        self.rows: list[np.ndarray] = []  # per block: (c, 3 + 16 + 16 + 2)
        self.samples = 0

    def feed(self, block: np.ndarray) -> None:
        a = self.a
        raw_data = block[:, a.data_channel]
        raw_sync = block[:, a.sync_channel]
        clip = (np.abs(raw_data) >= CLIP_FS) | (np.abs(raw_sync) >= CLIP_FS)
        x_new = self.inverse.process(raw_data) * a.data_sign
        sync_new = raw_sync.astype(np.float64) * a.sync_sign
        self.sync = np.concatenate([self.sync, sync_new])
        self.x = np.concatenate([self.x, x_new])
        self.clip = np.concatenate([self.clip, clip])
        self.samples += block.shape[0]
        self._cut(final=False)

    def finish(self) -> None:
        self._cut(final=True)

    def _cut(self, final: bool) -> None:
        n = self.sync.size
        edges = find_edges(self.sync, self.a.sync_swing_fs, self.min_sep)
        cycles = assemble_cycles(edges, period_hint=self.period)
        limit = n - (0 if final else self.margin)
        glob_fall = cycles.fall + self.offset
        take = (cycles.next_fall < limit) & (glob_fall > self.last_fall + 0.5 * self.period)
        take &= cycles.fall >= 0
        idx = np.flatnonzero(take)
        if idx.size:
            sel_fall, sel_rise, sel_next = cycles.fall[idx], cycles.rise[idx], cycles.next_fall[idx]
            sub = Cycles(sel_fall, sel_rise, sel_next, cycles.swing[idx])
            bounds = slot_bounds(sub)
            levels, centers = slot_levels(self.x, bounds)
            # clipped anywhere in the cycle
            cs = np.concatenate([[0], np.cumsum(self.clip)])
            lo = np.floor(sel_fall).astype(np.int64)
            hi = np.minimum(np.ceil(sel_next).astype(np.int64), n)
            clipped = (cs[hi] - cs[lo]) > 0
            rows = np.column_stack(
                [
                    sel_fall + self.offset,
                    sel_rise + self.offset,
                    sel_next + self.offset,
                    levels,
                    centers + self.offset,
                    cycles.swing[idx],
                    clipped.astype(np.float64),
                ]
            )
            self.rows.append(rows)
            self.last_fall = float(rows[-1, 0])
            self.period = float(np.median(sel_next - sel_fall))
            keep_from = int(np.floor(sel_next[-1])) - self.margin
        else:
            # No whole cycle here (silence, a pulled cable): keep only what may hold one.
            keep_from = n - int(2.5 * self.period) - self.margin
        if final:
            return
        keep_from = max(0, min(keep_from, n - self.margin))
        self.sync = self.sync[keep_from:]
        self.x = self.x[keep_from:]
        self.clip = self.clip[keep_from:]
        self.offset += keep_from

    def table(self) -> np.ndarray:
        width = 3 + 2 * SIGNAL.slots_per_cycle + 2
        if not self.rows:
            return np.zeros((0, width))
        return np.concatenate(self.rows, axis=0)


UNRING_CHUNK = 8192  # cycles per chunk of the ringing correction (bounded memory)


def _unring(levels: np.ndarray, table: np.ndarray, contiguous: np.ndarray, analysis: Analysis):
    """Take the anti-aliasing filter's ringing out of the slot levels, chunk by chunk with one
    cycle of overlap on each side (the correction reaches a few slots only)."""
    n = levels.shape[0]
    out = np.empty_like(levels)
    for start in range(0, n, UNRING_CHUNK):
        stop = min(n, start + UNRING_CHUNK)
        lo, hi = max(0, start - 1), min(n, stop + 1)
        sub = Cycles(table[lo:hi, 0], table[lo:hi, 1], table[lo:hi, 2], table[lo:hi, 0])
        bounds = slot_bounds(sub)
        wa, wb = slot_windows(bounds)
        e, ds = leak_weights(analysis.step, bounds, wa, wb)
        cont = contiguous[lo:hi].copy()
        fixed = unmix(levels[lo:hi], e, ds, cont)
        out[start:stop] = fixed[start - lo : start - lo + (stop - start)]
    return out


def frames_from_cycles(table: np.ndarray, analysis: Analysis) -> DecodeResult:
    """Re-anchor, flag, and time-stamp the collected cycles."""
    fs = analysis.sample_rate_hz
    s = SIGNAL.slots_per_cycle
    fall, _, next_fall = table[:, 0], table[:, 1], table[:, 2]
    levels = table[:, 3 : 3 + s]
    centers = table[:, 3 + s : 3 + 2 * s]
    swing = table[:, 3 + 2 * s]
    clipped = table[:, 4 + 2 * s] > 0
    n = fall.size
    contiguous = np.zeros(n, dtype=bool)
    if n > 1:
        contiguous[1:] = np.abs(fall[1:] - next_fall[:-1]) < 1.0
    if analysis.step is not None:
        levels = _unring(levels, table, contiguous, analysis)
    values, isolated = reanchor(levels, centers, contiguous, analysis.coupling.order)
    flags = np.zeros(n, dtype=np.int64)
    gap = np.zeros(n, dtype=bool)
    gap[1:] = ~contiguous[1:]
    flags[gap] |= FLAG_GAP_BEFORE
    flags[clipped] |= FLAG_CLIPPED
    weak = swing < max(WEAK_SWING_FS, 0.5 * analysis.sync_swing_fs)
    flags[weak] |= FLAG_WEAK
    flags[isolated] |= FLAG_NOT_LOCKED
    gaps = []
    for i in np.flatnonzero(gap):
        missing = (fall[i] - next_fall[i - 1]) / fs
        gaps.append(
            {
                "t_s": round(float(fall[i] / fs), 6),
                "missing_s": round(float(missing), 6),
                "missing_cycles": int(round(missing * analysis.cycle_hz)),
            }
        )
    periods = (next_fall - fall) / fs
    report: dict[str, Any] = analysis.to_report()
    report.update(
        {
            "frames": int(n),
            "cycle_hz": float(1.0 / np.median(periods)) if n else analysis.cycle_hz,
            "cycle_hz_min": float(1.0 / periods.max()) if n else None,
            "cycle_hz_max": float(1.0 / periods.min()) if n else None,
            "gaps": gaps,
            "clipped_frames": int(clipped.sum()),
            "weak_frames": int(weak.sum()),
            "first_frame_s": float(fall[0] / fs) if n else None,
        }
    )
    return DecodeResult(t_s=fall / fs, values=values, flags=flags, report=report)


def decode_array(
    audio: np.ndarray, sample_rate_hz: float, progress: Progress | None = None
) -> DecodeResult:
    """Decode a whole (n, 2) recording held in memory (tests, vectors, the live path's twin)."""
    audio = np.asarray(audio)
    if audio.ndim != 2 or audio.shape[1] != 2:
        raise DecodeError("the recording must have two channels: left the multiplexer, right the sync")
    analysis = analyse(audio, sample_rate_hz)
    cutter = CycleCutter(analysis)
    block = int(BLOCK_S * sample_rate_hz)
    for start in range(0, audio.shape[0], block):
        cutter.feed(audio[start : start + block])
        if progress:
            progress(min(1.0, (start + block) / audio.shape[0]))
    cutter.finish()
    result = frames_from_cycles(cutter.table(), analysis)
    result.report["duration_s"] = audio.shape[0] / sample_rate_hz
    result.report["sample_rate_hz"] = sample_rate_hz
    return result


def decode_file(path: str | Path, progress: Progress | None = None) -> DecodeResult:
    """Decode a stereo WAV file in blocks (bounded memory, any length)."""
    with open_wav(path) as wav:
        fs = float(wav.samplerate)
        analysis = analyse_file(wav)
        cutter = CycleCutter(analysis)
        wav.seek(0)
        total = max(1, wav.frames)
        block = int(BLOCK_S * fs)
        done = 0
        for chunk in wav.blocks(blocksize=block, dtype="float32", always_2d=True):
            cutter.feed(chunk)
            done += chunk.shape[0]
            if progress:
                progress(min(1.0, done / total))
        cutter.finish()
        result = frames_from_cycles(cutter.table(), analysis)
        result.report["duration_s"] = done / fs
        result.report["sample_rate_hz"] = fs
        result.report["truncated"] = bool(wav.truncated or done < wav.frames)
    if len(result) == 0:
        raise DecodeError(
            "found the sync signal but no complete cycle: is the recording long enough "
            "(at least a second)?"
        )
    return result
