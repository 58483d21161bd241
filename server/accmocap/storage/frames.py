"""Decoded frames kept beside a recording: lossless (float64) in an .npz blob.

frames.csv is stored too (written by the decoder's FramesCsvWriter, so it is byte for byte the
CLI's); calibrated CSV and the binary form are made from the .npz on request.
"""

from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path

import numpy as np

from accmocap.signal import SIGNAL

# the .npz members and their dtypes (little-endian, as np.savez writes them here)
_COLUMNS = (("t_s", np.dtype("<f8")), ("values", np.dtype("<f8")), ("flags", np.dtype("<i8")))
_COPY_BYTES = 1 << 20


def load_frames_npz(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    with np.load(path) as data:
        return data["t_s"], data["values"], data["flags"]


def map_frames_npz(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The .npz's columns as read-only memory maps, so a range of frames reads only its own
    bytes (the review page fetches an hour in ranges); loaded whole where a member is
    compressed. The same arrays as load_frames_npz."""
    path = Path(path)
    maps = []
    with zipfile.ZipFile(path) as zf, open(path, "rb") as raw:
        for name, _ in _COLUMNS:
            info = zf.getinfo(f"{name}.npy")
            if info.compress_type != zipfile.ZIP_STORED:
                return load_frames_npz(path)
            # the member's bytes start after its local header (whose extra field may differ
            # from the central directory's)
            raw.seek(info.header_offset)
            local = raw.read(30)
            start = info.header_offset + 30 + int.from_bytes(local[26:28], "little")
            start += int.from_bytes(local[28:30], "little")
            with zf.open(info) as fh:
                version = np.lib.format.read_magic(fh)
                if version == (1, 0):
                    shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
                else:
                    shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
                offset = start + fh.tell()
            if int(np.prod(shape)) == 0:
                maps.append(np.zeros(shape, dtype=dtype))
                continue
            maps.append(
                np.memmap(
                    path,
                    dtype=dtype,
                    mode="r",
                    offset=offset,
                    shape=shape,
                    order="F" if fortran else "C",
                )
            )
    return maps[0], maps[1], maps[2]


class FramesNpzWriter:
    """frames.npz written as the frames come (a decoder's FrameSink), so a decode holds none of
    them: each column is spooled to a temporary file, and close() stores the spools as the
    members np.savez would write (np.load reads it the same). Memory is flat in the take's
    length (issue 9 item 8: the worker held every frame of an hour, and copies of them)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._dir = tempfile.TemporaryDirectory(prefix=".frames-", dir=self.path.parent)
        self._spools = [open(Path(self._dir.name) / name, "wb") for name, _ in _COLUMNS]  # noqa: SIM115
        self.count = 0
        self.width = SIGNAL.data_slots  # values per frame

    def __call__(self, t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> None:
        values = np.asarray(values)
        self.width = values.shape[1]
        for spool, (_, dtype), column in zip(self._spools, _COLUMNS, (t_s, values, flags)):
            spool.write(np.ascontiguousarray(column, dtype=dtype).tobytes())
        self.count += len(t_s)

    def close(self) -> None:
        shapes = ((self.count,), (self.count, self.width), (self.count,))
        with zipfile.ZipFile(self.path, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
            for spool, (name, dtype), shape in zip(self._spools, _COLUMNS, shapes):
                spool.close()
                with zf.open(f"{name}.npy", "w", force_zip64=True) as out:
                    header = {"descr": dtype.str, "fortran_order": False, "shape": shape}
                    np.lib.format.write_array_header_1_0(out, header)
                    with open(spool.name, "rb") as src:
                        while chunk := src.read(_COPY_BYTES):
                            out.write(chunk)
        self._dir.cleanup()

    def discard(self) -> None:
        for spool in self._spools:
            spool.close()
        self._dir.cleanup()
