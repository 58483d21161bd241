"""The batch decoder: learn the recording from its first seconds, then stream it in blocks.

1. Analysis (analysis.py): which channel is the sync, its polarity, the data channel's polarity,
   the cycle rate and the coupling.
2. Streaming (this file): every block is DC-restored, its sync edges found and its cycles cut into
   slot levels; a tail of samples carries a cycle across block boundaries. Blocks are bounded in
   samples (a header's claimed rate cannot make them large), a thread reads the next block while
   this one is decoded, and the frames go to a sink as they are made (decode_stream), so memory
   is flat in the recording's length; decode_file collects them.
3. Re-anchoring on the reference slot, the ringing correction and the quality flags
   (FrameAssembler), block by block with one cycle of context either side.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from accmocap.decode.analysis import (
    ANALYSIS_S,
    MAX_ANALYSIS_SAMPLES,
    Analysis,
    analyse,
    analyse_file,
)
from accmocap.decode.errors import DecodeError
from accmocap.decode.restore import BlockRestorer, Prepared
from accmocap.decode.result import DecodeResult
from accmocap.decode.ringing import leak_weights, unmix
from accmocap.decode.slots import cycle_levels, reanchor, slot_windows
from accmocap.decode.sync import (
    EDGE_SPAN,
    PERIOD_HISTORY,
    WEAK_SWING_FS,
    Cycles,
    assemble_cycles,
    find_edges,
    slot_bounds,
)
from accmocap.decode.tuning import tuning
from accmocap.decode.wav import Recording, open_wav, to_float32
from accmocap.signal import FLAG_CLIPPED, FLAG_GAP_BEFORE, FLAG_NOT_LOCKED, FLAG_WEAK, SIGNAL

if TYPE_CHECKING:  # pydantic only when a board profile is given (issue 9 item 8)
    from accmocap.board_profile import BoardProfile

BLOCK_S = 8.0  # seconds of audio per block
# ... but never more samples than 8 s at 96 kHz (6 MB of float32 stereo), whatever rate the
# header claims (issue 11): the frames are those of 8 s blocks at every rate the field has
MAX_BLOCK_SAMPLES = 768_000
READ_AHEAD_BLOCKS = 2  # blocks the reading thread may be ahead of the decoder
CLIP_FS = tuning(
    "frames", "clip_fs"
)  # |sample| at or above this counts as clipped (full scale 1.0)

Progress = Callable[[float], None]


class FrameSink(Protocol):
    """Where decode_stream puts the frames, a block at a time, in order."""

    def __call__(self, t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> None: ...


def block_samples(sample_rate_hz: float) -> int:
    """Samples per decode block: BLOCK_S of audio, at most MAX_BLOCK_SAMPLES."""
    return max(1, min(int(BLOCK_S * sample_rate_hz), MAX_BLOCK_SAMPLES))


class CycleCutter:
    """Feeds consecutive blocks; collects one row of slot levels per complete cycle."""

    def __init__(self, analysis: Analysis, sink: FrameSink) -> None:
        self.a = analysis
        self.restore = BlockRestorer(analysis.coupling, analysis.sample_rate_hz, analysis.data_sign)
        self.period = analysis.fs_per_cycle  # samples
        self.min_sep = max(2, int(0.25 * self.period / 2))
        self.margin = 4 * EDGE_SPAN + 4
        self.offset = 0  # global sample index of the buffer's first sample
        self.sync = np.zeros(0, dtype=np.float32)
        self.x = np.zeros(0)
        self.clip: np.ndarray | None = None  # per-sample clipped mask, once anything clipped
        self.last_fall = -np.inf  # global position of the last cycle taken
        self.history = np.zeros(0)  # periods of the latest candidate cycles (samples)
        self.frames = FrameAssembler(analysis, sink)
        self._held: Prepared | None = None  # the block whose buffers self.x and self.sync are in
        # what a block usually carries over from the one before (a cycle and the margin): room
        # for it in front of each prepared block's buffers, so the block is not copied again
        self.room = int(4 * self.period) + 2 * self.margin

    def prepare(self, block: np.ndarray) -> Prepared:
        """The per-sample part of ``feed`` (DC restoration, the sync channel, the peak), which
        decode_stream runs on its reading thread; blocks in order, one thread at a time."""
        a = self.a
        return self.restore.prepare(block, a.data_channel, a.sync_channel, a.sync_sign, self.room)

    def feed(self, block: np.ndarray | Prepared) -> None:
        """The next block, raw or prepared (by this cutter's prepare; its buffers are the
        cutter's from now on, and written again for a later block)."""
        a = self.a
        ready = block if isinstance(block, Prepared) else self.prepare(block)
        block = ready.block
        self.x, self.sync = ready.join(self.x, self.sync)
        # the block before's buffers held self.x and self.sync until now: free to write again
        if self._held is not None:
            self.restore.recycle(self._held)
        self._held = ready
        # clipping is rare: keep a per-sample mask only from the first block that clips
        if self.clip is not None or (block.size and ready.peak >= CLIP_FS):
            block = to_float32(block)
            raw_data = block[:, a.data_channel]
            raw_sync = block[:, a.sync_channel]
            clip = (np.abs(raw_data) >= CLIP_FS) | (np.abs(raw_sync) >= CLIP_FS)
            if self.clip is None:
                self.clip = np.zeros(self.x.size - clip.size, dtype=bool)
            self.clip = np.concatenate([self.clip, clip])
        self._cut(final=False)

    def finish(self) -> dict[str, Any]:
        """Decode what is left; the report."""
        self._cut(final=True)
        return self.frames.finish()

    def _cut(self, final: bool) -> None:
        n = self.sync.size
        edges = find_edges(self.sync, self.a.sync_swing_fs, self.min_sep)
        cycles, cand_fall, cand_period = assemble_cycles(
            edges, period_hint=self.period, history=self.history
        )
        limit = n - (0 if final else self.margin)
        glob_fall = cycles.fall + self.offset
        take = (cycles.next_fall < limit) & (glob_fall > self.last_fall + 0.5 * self.period)
        idx = np.flatnonzero(take)
        if idx.size:
            sel_fall, sel_rise, sel_next = cycles.fall[idx], cycles.rise[idx], cycles.next_fall[idx]
            levels, _ = cycle_levels(self.x, sel_fall, sel_rise, sel_next)
            # clipped anywhere in the cycle
            if self.clip is not None:
                cs = np.concatenate([[0], np.cumsum(self.clip)])
                lo = np.floor(sel_fall).astype(np.int64)
                hi = np.minimum(np.ceil(sel_next).astype(np.int64), n)
                clipped = (cs[hi] - cs[lo]) > 0
            else:
                clipped = np.zeros(idx.size, dtype=bool)
            rows = np.column_stack(
                [
                    sel_fall + self.offset,
                    sel_rise + self.offset,
                    sel_next + self.offset,
                    levels,
                    cycles.swing[idx],
                    clipped.astype(np.float64),
                ]
            )
            self.frames.push(rows)
            self.last_fall = float(rows[-1, 0])
            self.period = float(np.median(sel_next - sel_fall))
            keep_from = int(np.floor(sel_next[-1])) - self.margin
        else:
            # No whole cycle here (silence, a pulled cable): keep only what may hold one.
            keep_from = n - int(2.5 * self.period) - self.margin
        if final:
            return
        keep_from = max(0, min(keep_from, n - self.margin))
        # candidates before the next buffer's start will not be seen again: they are history
        seen = cand_period[cand_fall < keep_from]
        if seen.size:
            self.history = np.concatenate([self.history, seen])[-PERIOD_HISTORY:]
        self.sync = self.sync[keep_from:]
        self.x = self.x[keep_from:]
        if self.clip is not None:
            self.clip = self.clip[keep_from:]
        self.offset += keep_from


# Columns of a cycle row (CycleCutter -> FrameAssembler).
_FALL, _RISE, _NEXT = 0, 1, 2
_LEVELS = slice(3, 3 + SIGNAL.slots_per_cycle)
_SWING = 3 + SIGNAL.slots_per_cycle
_CLIPPED = _SWING + 1


CONTEXT = 2  # cycles of context either side: re-anchoring needs one, the ringing correction two


class FrameAssembler:
    """Cycle rows in, frames out, block by block: re-anchoring and the ringing correction need
    cycles either side, so the last rows of each push wait for the next (bounded memory)."""

    def __init__(self, analysis: Analysis, sink: FrameSink) -> None:
        self.a = analysis
        self.sink = sink
        self.pending = np.zeros((0, _CLIPPED + 1))
        self.context = 0  # leading rows of pending already emitted, kept as context only
        self.count = 0  # frames emitted
        self.first_t: float | None = None  # s, the first frame's
        self.gaps: list[dict[str, float | int]] = []
        self.periods: list[np.ndarray] = []
        self.clipped = 0
        self.weak = 0
        self.last_end: float | None = None  # where the last emitted frame's cycle ended

    def push(self, rows: np.ndarray) -> None:
        buf = np.concatenate([self.pending, rows]) if self.pending.size else rows
        start = self.context
        stop = buf.shape[0] - CONTEXT
        if stop <= start:
            self.pending = buf
            return
        self._emit(buf, start, stop)
        keep = min(buf.shape[0], 2 * CONTEXT)
        self.pending = buf[-keep:]
        self.context = keep - CONTEXT

    def finish(self) -> dict[str, Any]:
        """The last frames, and the report."""
        buf = self.pending
        start = self.context
        if buf.shape[0] > start:
            self._emit(buf, start, buf.shape[0])
        a = self.a
        fs = a.sample_rate_hz
        periods = np.concatenate(self.periods) / fs if self.periods else np.zeros(0)
        n = self.count
        report: dict[str, Any] = a.to_report()
        report.update(
            {
                "frames": int(n),
                "cycle_hz": float(1.0 / np.median(periods)) if n else a.cycle_hz,
                "cycle_hz_min": float(1.0 / periods.max()) if n else None,
                "cycle_hz_max": float(1.0 / periods.min()) if n else None,
                "gaps": self.gaps,
                "clipped_frames": self.clipped,
                "weak_frames": self.weak,
                "first_frame_s": self.first_t,
            }
        )
        return report

    def _emit(self, buf: np.ndarray, start: int, stop: int) -> None:
        """Frames for buf[start:stop], using the rows around them as context."""
        a = self.a
        fs = a.sample_rate_hz
        fall, next_fall = buf[:, _FALL], buf[:, _NEXT]
        n = buf.shape[0]
        contiguous = np.zeros(n, dtype=bool)
        contiguous[1:] = np.abs(fall[1:] - next_fall[:-1]) < 1.0
        levels = buf[:, _LEVELS]
        if a.step is not None:
            bounds = slot_bounds(Cycles(fall, buf[:, _RISE], next_fall, buf[:, _SWING]))
            wa, wb = slot_windows(bounds)
            centers = 0.5 * (wa + wb)
            e, ds = leak_weights(a.step, bounds, wa, wb)
            levels = unmix(levels, e, ds, contiguous)
        else:
            _, centers = cycle_levels(None, fall, buf[:, _RISE], next_fall)
        values, anchored, relocking = reanchor(levels, centers, contiguous, a.coupling.order)
        # a cycle with nothing before it cannot be anchored: it is dropped, and the frame after
        # it says there was a gap
        gap_all = ~contiguous.copy()
        gap_all[1:] |= ~anchored[:-1]
        rows = np.arange(start, stop)
        rows = rows[anchored[start:stop]]
        flags = np.zeros(rows.size, dtype=np.int64)
        gap = gap_all[rows]
        if self.count == 0 and rows.size:
            gap[0] = False  # the recording's first frame has nothing before it
        flags[gap] |= FLAG_GAP_BEFORE
        clipped = buf[rows, _CLIPPED] > 0
        flags[clipped] |= FLAG_CLIPPED
        weak = buf[rows, _SWING] < max(WEAK_SWING_FS, 0.5 * a.sync_swing_fs)
        flags[weak] |= FLAG_WEAK
        flags[relocking[rows]] |= FLAG_NOT_LOCKED
        for k in np.flatnonzero(gap):
            i = rows[k]
            # the gap runs from the end of the last frame emitted (in this call or before)
            prev_end = next_fall[rows[k - 1]] if k > 0 else self.last_end
            if prev_end is None:
                prev_end = fall[i]
            missing = (fall[i] - prev_end) / fs
            self.gaps.append(
                {
                    "t_s": round(float(fall[i] / fs), 6),
                    "missing_s": round(float(missing), 6),
                    "missing_cycles": round(missing * a.cycle_hz),
                }
            )
        if not rows.size:
            return
        self.last_end = float(next_fall[rows[-1]])
        t = fall[rows] / fs
        if self.first_t is None:
            self.first_t = float(t[0])
        self.count += rows.size
        # the values as float32, then float64 again: the frames' precision, stated once
        self.sink(t, values[rows].astype(np.float32).astype(np.float64), flags)
        self.periods.append((next_fall - fall)[rows])
        self.clipped += int(clipped.sum())
        self.weak += int(weak.sum())


class _Collect:
    """A FrameSink that keeps every frame (decode_file, decode_array)."""

    def __init__(self) -> None:
        self.t: list[np.ndarray] = []
        self.values: list[np.ndarray] = []
        self.flags: list[np.ndarray] = []

    def __call__(self, t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> None:
        self.t.append(t_s)
        self.values.append(values)
        self.flags.append(flags)

    def result(self, report: dict[str, Any]) -> DecodeResult:
        t = np.concatenate(self.t) if self.t else np.zeros(0)
        values = np.concatenate(self.values) if self.values else np.zeros((0, SIGNAL.data_slots))
        flags = np.concatenate(self.flags) if self.flags else np.zeros(0, dtype=np.int64)
        return DecodeResult(t_s=t, values=values, flags=flags, report=report)


def decode_array(
    audio: np.ndarray,
    sample_rate_hz: float,
    progress: Progress | None = None,
    board: BoardProfile | None = None,
) -> DecodeResult:
    """Decode a whole (n, 2) recording held in memory (tests, vectors, the live path's twin)."""
    audio = np.asarray(audio)
    if audio.ndim != 2 or audio.shape[1] != 2:
        raise DecodeError(
            "the recording must have two channels: left the multiplexer, right the sync"
        )
    win = min(int(ANALYSIS_S * sample_rate_hz), MAX_ANALYSIS_SAMPLES)
    later = (audio[s : s + win] for s in range(win, audio.shape[0], win))
    analysis = analyse(audio[:win], sample_rate_hz, board, later)
    frames = _Collect()
    cutter = CycleCutter(analysis, frames)
    block = block_samples(sample_rate_hz)
    for start in range(0, audio.shape[0], block):
        cutter.feed(audio[start : start + block])
        if progress:
            progress(min(1.0, (start + block) / audio.shape[0]))
    report = cutter.finish()
    report["duration_s"] = audio.shape[0] / sample_rate_hz
    report["sample_rate_hz"] = sample_rate_hz
    return frames.result(report)


def decode_file(
    path: str | Path, progress: Progress | None = None, board: BoardProfile | None = None
) -> DecodeResult:
    """Decode a stereo WAV file in blocks (bounded memory but for the frames, any length)."""
    frames = _Collect()
    report = decode_stream(path, frames, progress, board)
    return frames.result(report)


def decode_stream(
    path: str | Path,
    sink: FrameSink,
    progress: Progress | None = None,
    board: BoardProfile | None = None,
    on_analysis: Callable[[Analysis], None] | None = None,
) -> dict[str, Any]:
    """Decode a stereo WAV file in blocks, handing the frames to ``sink`` as they are made;
    returns the report. Memory is flat in the recording's length. ``on_analysis`` sees what the
    analysis found before any frame is made (and may raise to stop there)."""
    with open_wav(path) as wav:
        fs = float(wav.samplerate)
        analysis = analyse_file(wav, board)
        if on_analysis is not None:
            on_analysis(analysis)
        cutter = CycleCutter(analysis, sink)
        wav.seek(0)
        total = max(1, wav.frames)
        done = 0
        # a 16-bit file is read as stored where the kernel converts it in its one pass
        as_stored = cutter.restore.kernel
        for ready in _read_ahead(wav, block_samples(fs), cutter.prepare, as_stored):
            cutter.feed(ready)
            done += ready.block.shape[0]
            if progress:
                progress(min(1.0, done / total))
        report = cutter.finish()
        report["duration_s"] = done / fs
        report["sample_rate_hz"] = fs
        report["truncated"] = bool(wav.truncated or done < wav.frames)
    if cutter.frames.count == 0:
        raise DecodeError(
            "found the sync signal but no complete cycle: is the recording long enough "
            "(at least a second)?"
        )
    return report


def _read_ahead(
    wav: Recording, block: int, prepare: Callable[[np.ndarray], Prepared], as_stored: bool = False
) -> Iterator[Prepared]:
    """The file's blocks, read and prepared (DC-restored: CycleCutter.prepare) by a thread of
    their own while the caller decodes the last one (libsndfile and the kernel let go of the
    GIL: on a second core the read and the per-sample pass cost the decode about nothing)."""
    blocks: queue.Queue = queue.Queue(maxsize=READ_AHEAD_BLOCKS)
    stop = threading.Event()

    def put(item: object) -> None:
        while not stop.is_set():
            try:
                blocks.put(item, timeout=0.1)
                return
            except queue.Full:
                continue

    def read() -> None:
        try:
            for chunk in wav.chunks(block, as_stored):
                put(prepare(chunk))
                if stop.is_set():
                    return
            put(None)
        except BaseException as exc:  # noqa: BLE001 - handed to the decoding thread
            put(exc)

    reader = threading.Thread(target=read, name="wav-read-ahead", daemon=True)
    reader.start()
    try:
        while (item := blocks.get()) is not None:
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        reader.join()
