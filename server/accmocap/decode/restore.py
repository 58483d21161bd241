"""The inverse coupling over a block of the recording, fast where the C kernel is built.

`_kernels.inverse_coupling` fuses, in one pass over the interleaved block, picking the data
channel, the polarity, the inverse's FIR part and its running sums (dc_restore.InverseCoupling
is the same filter, run by scipy: the fallback, and the reference the tests hold the kernel to).
"""

from __future__ import annotations

import numpy as np

from accmocap.decode.dc_restore import Coupling, InverseCoupling, digital_highpass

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
