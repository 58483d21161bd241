"""The inverse coupling over a block of the recording, fast where the C kernel is built.

`_kernels.inverse_coupling` fuses, in one pass over the interleaved block, picking the data
channel, the polarity, the inverse's FIR part and its running sums (dc_restore.InverseCoupling
is the same filter, run by scipy: the fallback, and the reference the tests hold the kernel to).
"""

from __future__ import annotations

import collections
from typing import NamedTuple

import numpy as np

from accmocap.decode.dc_restore import Coupling, InverseCoupling, digital_highpass
from accmocap.decode.wav import to_float32

try:  # built by `pip install -e .` where a C compiler exists (setup.py); optional
    from accmocap.decode import _kernels
except ImportError:  # pragma: no cover - exercised on machines without a compiler
    _kernels = None


class BlockRestorer:
    """DC-restore one channel of consecutive (frames, channels) float32 blocks."""

    def __init__(self, coupling: Coupling, fs_hz: float, sign: float, use_kernel: bool = True):
        self.order = coupling.order
        self.sign = float(sign)
        if self.order == 0:
            taps = np.array([1.0])
        else:
            b, a = digital_highpass(coupling, fs_hz)
            taps = a / b[0]
        self.taps = np.ascontiguousarray(taps * self.sign)
        self.state = np.zeros(self.taps.size - 1 + self.order)
        self.kernel = _kernels is not None and use_kernel
        # buffers of blocks the caller is done with (recycle): a new block's are written into
        # them rather than into fresh memory, whose first touch costs a page fault per 4 kB
        # (a sixth of the per-sample pass); appended and popped from either thread
        self._spare: collections.deque[tuple[np.ndarray, np.ndarray]] = collections.deque()
        self._fallback = None if self.kernel else InverseCoupling(coupling, fs_hz, use_kernel=False)

    def process(
        self, block: np.ndarray, channel: int, head: np.ndarray | None = None
    ) -> np.ndarray:
        """The restored channel of ``block``, after ``head`` (earlier restored samples that the
        caller keeps; joined here so the block is written once, in place)."""
        lead = 0 if head is None else head.size
        out = np.empty(lead + block.shape[0])
        if lead:
            out[:lead] = head
        if not self.kernel:
            x = self._fallback.process(block[:, channel])
            out[lead:] = -x if self.sign < 0 else x
            return out
        block = np.ascontiguousarray(block, dtype=np.float32)
        _kernels.inverse_coupling(
            block, channel, block.shape[1], out[lead:], self.taps, self.state, self.order
        )
        return out

    def prepare(
        self, block: np.ndarray, channel: int, sync_channel: int, sync_sign: float, room: int
    ) -> Prepared:
        """The restored channel of ``block``, its sync channel times ``sync_sign`` and its
        largest |sample|, each buffer with ``room`` unwritten samples in front for the caller's
        head (so it need not copy the block's again). One kernel call for a float32 block (the
        decode is bound by its passes over memory: issue 9 item 8); numpy's passes elsewhere.
        Blocks must be consecutive; any thread may run this (the kernel lets go of the GIL)."""
        n = block.shape[0]
        sync_dtype = np.result_type(np.float32, block.dtype)
        x, sync = self._buffers(room + n, sync_dtype)
        fast = block.dtype in (np.float32, np.int16) and block.flags.c_contiguous
        if self.kernel and fast:
            kernel = _kernels.demux_block if block.dtype == np.float32 else _kernels.demux_block_i16
            peak = kernel(
                block,
                channel,
                block.shape[1],
                x[room:],
                self.taps,
                self.state,
                self.order,
                sync_channel,
                float(sync_sign),
                sync[room:],
            )
            # compared with the clipping level in float32, as numpy's max of the block was
            return Prepared(block, x, sync, np.float32(peak), room)
        block = to_float32(block)  # an int16 block without the kernel: libsndfile's floats
        raw_sync = block[:, sync_channel]
        sync[room:] = raw_sync if sync_sign > 0 else -raw_sync
        x[room:] = self.process(block, channel)
        peak = max(block.max(), -block.min()) if block.size else np.float32(0)
        return Prepared(block, x, sync, peak, room)

    def _buffers(self, size: int, sync_dtype: np.dtype) -> tuple[np.ndarray, np.ndarray]:
        while self._spare:
            try:
                x, sync = self._spare.popleft()
            except IndexError:  # taken by the other thread meanwhile
                break
            if x.size == size and sync.dtype == sync_dtype:
                return x, sync
        return np.empty(size), np.empty(size, dtype=sync_dtype)

    def recycle(self, done: Prepared) -> None:
        """``done``'s buffers may be written again: nothing reads them any more (the caller's
        word). A couple are kept; the last block's, of another size, are let go."""
        if len(self._spare) < 2:
            self._spare.append((done.x, done.sync))


class Prepared(NamedTuple):
    """A block made ready by BlockRestorer.prepare: the samples from ``room`` on are its.
    ``block`` is as read: float32, or int16 from a 16-bit file (wav.to_float32 converts it)."""

    block: np.ndarray
    x: np.ndarray
    sync: np.ndarray
    peak: np.floating
    room: int

    def join(self, head_x: np.ndarray, head_sync: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, sync) with the earlier samples in front: in the room when they fit."""
        return _join(head_x, self.x, self.room), _join(head_sync, self.sync, self.room)


def _join(head: np.ndarray, buf: np.ndarray, room: int) -> np.ndarray:
    lead = head.size
    if lead > room:
        return np.concatenate([head, buf[room:]])
    out = buf[room - lead :]
    out[:lead] = head
    return out
