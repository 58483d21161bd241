"""The compact binary form of the frames for the web (specified in shared/frames-binary.md).

Little-endian; a 32-byte header, then columnar blocks: t as float64[n], each of the 15 value
columns as float32[n], flags as uint8[n]. Each block starts on a multiple of 8 bytes from the
start, so a browser can view them with typed arrays without copying.
"""

from __future__ import annotations

import struct

import numpy as np

MAGIC = b"AMFR"
VERSION = 1
HEADER_BYTES = 32
FLAG_CALIBRATED = 1  # header options bit 0: values are in g, not full-scale units
_HEADER = struct.Struct("<4sHHIIIdI")  # magic, version, columns, count, header, options, t0, pad


def _pad8(n: int) -> int:
    return (-n) % 8


def encode_frames(
    t_s: np.ndarray, values: np.ndarray, flags: np.ndarray, *, calibrated: bool
) -> bytes:
    n = int(t_s.shape[0])
    columns = int(values.shape[1]) if values.ndim == 2 else 0
    t0 = float(t_s[0]) if n else 0.0
    options = FLAG_CALIBRATED if calibrated else 0
    header = _HEADER.pack(MAGIC, VERSION, columns, n, HEADER_BYTES, options, t0, 0)
    assert len(header) == HEADER_BYTES
    parts = [header, np.ascontiguousarray(t_s, dtype="<f8").tobytes()]
    col_block = np.ascontiguousarray(np.asarray(values, dtype="<f4").T).tobytes()
    parts.append(col_block)
    parts.append(b"\0" * _pad8(4 * n * columns))
    parts.append(np.clip(flags, 0, 255).astype(np.uint8).tobytes())
    return b"".join(parts)


def decode_frames(data: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """The inverse of encode_frames (for tests and Python clients)."""
    magic, version, columns, n, header_bytes, options, _t0, _ = _HEADER.unpack_from(data, 0)
    if magic != MAGIC or version != VERSION:
        raise ValueError("not accmocap binary frames (version 1)")
    pos = header_bytes
    t_s = np.frombuffer(data, dtype="<f8", count=n, offset=pos)
    pos += 8 * n
    values = np.frombuffer(data, dtype="<f4", count=n * columns, offset=pos).reshape(columns, n).T
    pos += 4 * n * columns + _pad8(4 * n * columns)
    flags = np.frombuffer(data, dtype=np.uint8, count=n, offset=pos)
    return t_s, values, flags, bool(options & FLAG_CALIBRATED)
