"""The paper's simple demultiplexer (Tiesel & Loviscach 2006, section 3), as a baseline.

Sync on the right channel's falling edges (threshold midway between its robust low and high
levels), split each cycle into 16 equal slots, average the settled middle half of each slot,
subtract the reference slot. No DC restoration: DESIGN.md section 1 explains why this is
wrong behind AC coupling, and the benchmarks measure by how much.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf

from accmocap.decode.errors import DecodeError
from accmocap.decode.result import DecodeResult
from accmocap.signal import FLAG_CLIPPED, FLAG_GAP_BEFORE, SIGNAL

SETTLED_FROM = 0.25  # average slot fraction [0.25, 0.75): away from the AA filter's ringing
SETTLED_TO = 0.75
CLIP_LEVEL_FS = 0.999
GAP_TOLERANCE = 0.1  # a cycle this much longer/shorter than its neighbours' median: a gap
OVERLAP_S = 0.5  # decode_paper_file's blocks overlap by this: many cycles at any 555 rate

_SLOTS = SIGNAL.slots_per_cycle
# value column (sensor * 3 + axis) -> slot
_COLUMN_SLOT = np.empty(SIGNAL.data_slots, dtype=int)
for _slot, (_s, _a) in enumerate(zip(SIGNAL.slot_sensor, SIGNAL.slot_axis)):
    _COLUMN_SLOT[3 * _s + _a] = _slot


def falling_edges(sync: np.ndarray) -> np.ndarray:
    """Sub-sample positions (in samples) where sync falls through its mid level."""
    lo, hi = np.percentile(sync, [5.0, 95.0])
    if hi - lo < 1e-4:
        raise DecodeError(
            "no sync signal on the right channel: is the right-channel cable connected?"
        )
    thr = 0.5 * (lo + hi)
    above = sync >= thr
    i = np.nonzero(above[:-1] & ~above[1:])[0]
    # one edge per half period at least: drop re-crossings from noise near the threshold
    if len(i) > 2:
        spacing = np.median(np.diff(i))
        keep = np.concatenate([[True], np.diff(i) > 0.5 * spacing])
        i = i[keep]
    a, b = sync[i], sync[i + 1]
    return i + (a - thr) / (a - b)


def decode_paper(audio: np.ndarray, sample_rate_hz: float) -> DecodeResult:
    """(n, 2) float samples -> one frame per complete cycle (the paper's method)."""
    audio = np.asarray(audio, dtype=float)
    if audio.ndim != 2 or audio.shape[1] < 2:
        raise DecodeError("the recording must be stereo: data on the left, sync on the right")
    data = audio[:, SIGNAL.data_channel]
    edges = falling_edges(audio[:, SIGNAL.sync_channel])
    if len(edges) < 2:
        raise DecodeError("fewer than two sync cycles in the recording: is it long enough?")
    start, stop = edges[:-1], edges[1:]
    slot_len = (stop - start) / _SLOTS
    k = np.arange(_SLOTS)[None, :]
    first = np.ceil(start[:, None] + (k + SETTLED_FROM) * slot_len[:, None]).astype(np.int64)
    last = np.floor(start[:, None] + (k + SETTLED_TO) * slot_len[:, None]).astype(np.int64)
    last = np.clip(np.maximum(last, first), 0, len(data) - 1)
    first = np.clip(first, 0, len(data) - 1)
    csum = np.concatenate([[0.0], np.cumsum(data)])
    means = (csum[last + 1] - csum[first]) / (last - first + 1)
    values = means[:, _COLUMN_SLOT] - means[:, [SIGNAL.reference_slot]]

    flags = np.zeros(len(start), dtype=np.int64)
    period = stop - start
    median = np.median(period)
    flags[np.abs(period - median) > GAP_TOLERANCE * median] |= FLAG_GAP_BEFORE
    clipped_at = np.nonzero(np.abs(data) >= CLIP_LEVEL_FS)[0]
    if len(clipped_at):
        s_i = np.searchsorted(clipped_at, np.floor(start).astype(np.int64))
        e_i = np.searchsorted(clipped_at, np.ceil(stop).astype(np.int64))
        flags[e_i > s_i] |= FLAG_CLIPPED
    return DecodeResult(
        t_s=start / sample_rate_hz,
        values=values,
        flags=flags,
        report={
            "method": "paper",
            "sample_rate_hz": float(sample_rate_hz),
            "cycle_hz": float(sample_rate_hz / median),
            "frames": len(start),
        },
    )


def decode_paper_file(path: str | Path, block_s: float = 60.0) -> DecodeResult:
    """Decode a WAV in blocks of block_s seconds (an hour-long file never sits in memory).

    Blocks overlap by OVERLAP_S; each keeps the frames whose falling edge lies in its own span.
    """
    try:
        f = sf.SoundFile(str(path))
    except (RuntimeError, sf.LibsndfileError) as exc:
        raise DecodeError(f"cannot read {path} as audio: {exc}") from None
    with f:
        rate = f.samplerate
        if f.channels < 2:
            raise DecodeError("the recording must be stereo: data on the left, sync on the right")
        span = int(block_s * rate)
        overlap = int(OVERLAP_S * rate)
        parts: list[DecodeResult] = []
        for start in range(0, max(f.frames, 1), span):
            f.seek(start)
            audio = f.read(span + overlap, dtype="float32", always_2d=True)
            if start > 0 and len(audio) <= overlap:
                break
            try:
                r = decode_paper(audio, rate)
            except DecodeError:
                if f.frames <= span + overlap:
                    raise
                continue  # a silent block (cable out): no frames there
            keep = r.t_s * rate < span
            parts.append(
                DecodeResult(r.t_s[keep] + start / rate, r.values[keep], r.flags[keep], r.report)
            )
    if not parts:
        raise DecodeError(
            "no sync signal on the right channel: is the right-channel cable connected?"
        )
    t_s = np.concatenate([p.t_s for p in parts])
    period = np.diff(t_s)
    return DecodeResult(
        t_s=t_s,
        values=np.concatenate([p.values for p in parts]),
        flags=np.concatenate([p.flags for p in parts]),
        report={
            "method": "paper",
            "sample_rate_hz": float(rate),
            "cycle_hz": float(1.0 / np.median(period))
            if len(period)
            else parts[0].report["cycle_hz"],
            "frames": len(t_s),
        },
    )
