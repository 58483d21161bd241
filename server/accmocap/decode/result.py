"""The decoder's output: one frame per cycle (DESIGN.md section 2), and frames.csv."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from accmocap.signal import SIGNAL

try:  # built by `pip install -e .` where a C compiler exists (setup.py); optional
    from accmocap.decode import _kernels
except ImportError:  # pragma: no cover - exercised on machines without a compiler
    _kernels = None

CSV_BLOCK_ROWS = 4096  # frames formatted at a time: ~70 s at 60 Hz, ~10 MB of scratch


@dataclass
class DecodeResult:
    t_s: np.ndarray  # (n,) seconds from the first sample to each cycle's falling edge
    values: np.ndarray  # (n, 15) full-scale units (DC-restored level minus reference), or g
    flags: np.ndarray  # (n,) int, bits of SIGNAL.flags
    report: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def to_csv(self, path: str | Path) -> None:
        write_frames_csv(path, self.t_s, self.values, self.flags)


def write_frames_csv(
    path: str | Path, t_s: np.ndarray, values: np.ndarray, flags: np.ndarray
) -> None:
    """frames.csv: header ``t,s1x,...,s5z,flags``; t and values as ``%.6f``, flags as ``%d``."""
    with open(path, "wb") as fh:
        writer = FramesCsvWriter(fh)
        writer.write(t_s, values, flags)


class FramesCsvWriter:
    """frames.csv written block by block as frames come (the header first).

    Python's ``"%.6f" % x`` per number took 0.8 s of a 20-minute decode's 2.5 s (issue 9 item 8);
    format_rows writes whole blocks to the same bytes (tested against it), in C where the kernel
    is built (without the GIL: the formatting overlaps the decoding), else with numpy.
    """

    def __init__(self, fh: IO[bytes]) -> None:
        self.fh = fh
        fh.write((",".join(SIGNAL.frame_columns) + "\n").encode())

    def write(self, t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> None:
        for start in range(0, len(t_s), CSV_BLOCK_ROWS):
            stop = start + CSV_BLOCK_ROWS
            self.fh.write(format_rows(t_s[start:stop], values[start:stop], flags[start:stop]))


def format_rows(t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> bytes:
    """The frames.csv rows of these frames, exactly as ``"%.6f,...,%.6f,%d\n"`` would write them
    (the C kernel's format_frames where it is built, else format_rows_numpy: the same bytes)."""
    if _kernels is None:
        return format_rows_numpy(t_s, values, flags)
    if len(t_s) == 0:
        return b""
    t = np.ascontiguousarray(t_s, dtype=np.float64)
    v = np.ascontiguousarray(values, dtype=np.float64).reshape(t.size, -1)
    fl = np.ascontiguousarray(flags, dtype=np.int64)
    return _kernels.format_frames(t, v, fl, v.shape[1])


def format_rows_numpy(t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> bytes:
    """format_rows with numpy's passes: ``%.6f`` is |x| * 10^6 rounded to an integer, printed with
    a point before its last six digits. The product is one float rounding away from the exact
    one, so a number whose product lies within that of a half (and anything non-finite or huge)
    is left to ``%`` itself."""
    n = len(t_s)
    if n == 0:
        return b""
    m = 1 + values.shape[1]
    x = np.empty((m, n))  # column by column: every step below runs along contiguous memory
    x[0] = t_s
    x[1:] = np.asarray(values).T
    fl = np.asarray(flags).astype(np.int64)
    ax = np.abs(x)
    with np.errstate(invalid="ignore"):
        y = ax * 1e6  # exact 10^6; y is within 2^-53 y of |x| 10^6
        half = np.abs(y - np.floor(y) - 0.5)
        odd = ~(ax < 1e9) | (half <= y * 1e-15)
    odd_rows = np.flatnonzero(odd.any(axis=0) | (fl < 0))
    r = np.rint(np.where(odd, 0.0, y)).astype(np.int64)  # no exact halves left: rint is round
    whole, frac = np.divmod(r, 1_000_000)
    neg = np.signbit(x) & ~odd
    digits = _digit_count(whole)
    groups = -(-int(digits.max()) // 3)  # whole digits, in threes
    lead = 3 * groups + 1  # room for the whole digits and a sign
    width = lead + 8  # then ".", six decimals and "," (or "\n" after the flags)
    f = np.maximum(fl, 0)
    fl_digits = _digit_count(f)
    fw = int(fl_digits.max()) + 1
    chars = np.empty((m * width + fw, n), dtype=np.uint8)  # a character position per row
    cells = chars[: m * width].reshape(m, width, n)
    for g in range(groups):  # three digits at a time, last group first
        at = lead - 3 * (g + 1)
        _three(whole % 1000, cells, at)
        whole //= 1000
    # no leading zeros (0 means "no character"), and "-" just before the first digit
    first = lead - digits
    for p in range(lead):
        cells[:, p] = np.where(p >= first, cells[:, p], np.where((p == first - 1) & neg, 45, 0))
    cells[:, lead] = ord(".")
    hi, lo = np.divmod(frac, 1000)
    _three(hi, cells, lead + 1)
    _three(lo, cells, lead + 4)
    cells[:, lead + 7] = ord(",")
    tail = chars[m * width :]
    tail[-1] = ord("\n")
    for j in range(fw - 1):
        tail[fw - 2 - j] = np.where(j < fl_digits, 48 + f % 10, 0)
        f //= 10
    rowwise = np.ascontiguousarray(chars.T)
    flat = rowwise.ravel()
    out = flat[flat != 0].tobytes()
    if odd_rows.size == 0:
        return out
    # splice in the rows `%` formats itself
    row_len = np.count_nonzero(rowwise, axis=1)
    ends = np.cumsum(row_len)
    row_fmt = ",".join(["%.6f"] * m) + ",%d\n"
    parts: list[bytes] = []
    at = 0
    for i in odd_rows:
        parts.append(out[at : ends[i] - row_len[i]])
        parts.append((row_fmt % (*x[:, i].tolist(), int(fl[i]))).encode())
        at = ends[i]
    parts.append(out[at:])
    return b"".join(parts)


def _three(v: np.ndarray, cells: np.ndarray, at: int) -> None:
    """Write 0 <= v < 1000 as three digits at positions at, at + 1, at + 2 of every cell."""
    cells[:, at] = _HUNDREDS[v]
    cells[:, at + 1] = _TENS[v]
    cells[:, at + 2] = _ONES[v]


# the characters of the three digits of 0 ... 999
_HUNDREDS = (48 + np.arange(1000) // 100).astype(np.uint8)
_TENS = (48 + np.arange(1000) // 10 % 10).astype(np.uint8)
_ONES = (48 + np.arange(1000) % 10).astype(np.uint8)


def _digit_count(v: np.ndarray) -> np.ndarray:
    """Decimal digits of non-negative integers (1 for 0)."""
    count = np.ones(v.shape, dtype=np.int64)
    p = 10
    while True:
        more = v >= p
        if not more.any():
            return count
        count += more
        p *= 10


def read_frames_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a frames.csv back: (t_s, values (n, 15), flags)."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return np.zeros(0), np.zeros((0, SIGNAL.data_slots)), np.zeros(0, dtype=int)
    return data[:, 0], data[:, 1:-1], data[:, -1].astype(int)
