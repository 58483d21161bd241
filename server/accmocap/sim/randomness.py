"""Random numbers that depend only on (seed, stream, index), never on how the work is blocked.

A simulation writes its WAV in blocks; noise drawn from one sequential generator would change
with the block size. Here every quantity indexed by an integer (a slot, a card sample) draws
from the chunk of a counter-seeded generator its index falls in, so any block sees the same
values.
"""

from __future__ import annotations

import numpy as np

CHUNK = 1 << 16
_INDEX_BIAS = 1 << 40  # indices may be negative (the pre-roll); generator seeds may not

# Streams: one integer per use, so adding a use never shifts another's numbers.
STREAM_SENSOR_ERRORS = 1
STREAM_CLOCK = 2
STREAM_EDGE_JITTER = 3
STREAM_SENSOR_NOISE = 4
STREAM_CARD_NOISE = 5
STREAM_EVENTS = 6
STREAM_MOTION = 7


def generator(seed: int, stream: int) -> np.random.Generator:
    """A sequential generator for one-off draws (sensor errors, schedules)."""
    return np.random.default_rng([int(seed), int(stream)])


def indexed_normal(seed: int, stream: int, start: int, count: int, width: int = 1) -> np.ndarray:
    """Standard normals for indices start .. start+count-1, shape (count, width)."""
    out = np.empty((count, width))
    if count <= 0:
        return out
    first = start // CHUNK
    last = (start + count - 1) // CHUNK
    pos = 0
    for chunk in range(first, last + 1):
        rng = np.random.default_rng([int(seed), int(stream), chunk + _INDEX_BIAS, width])
        values = rng.standard_normal((CHUNK, width))
        lo = max(start, chunk * CHUNK) - chunk * CHUNK
        hi = min(start + count, (chunk + 1) * CHUNK) - chunk * CHUNK
        out[pos : pos + hi - lo] = values[lo:hi]
        pos += hi - lo
    return out
