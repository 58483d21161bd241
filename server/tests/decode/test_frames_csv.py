"""frames.csv's rows are exactly what Python's ``"%.6f,...,%.6f,%d\\n" %`` writes, whether the C
kernel formats them or numpy's passes do (issue 9 item 8: the formatting was a third of the
command)."""

from __future__ import annotations

import numpy as np
import pytest
from accmocap.decode import result
from hypothesis import given, settings
from hypothesis import strategies as st

ROW = ",".join(["%.6f"] * 16) + ",%d\n"

# numbers where the integer shortcut must give way to `%`: halves of the sixth decimal, signed
# zeros, non-finite, huge and tiny
AWKWARD = [
    0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 1e300, -1e20, 5e-324, 5e-7, -5e-7, 2.5e-6,
    -1e-9, 999999999.9999995, 1e9, 0.1234565, 0.1234575, 1.0000005, -2.0000015, 3.5e-7, 4.5e-7,
    -4.5e-7, 123456789.123456789, 1e15, 1e16, -1e-300, 0.5, -0.5, 7e-7, 1.2345675,
]  # fmt: skip


def by_percent(t, v, f) -> bytes:
    return "".join(ROW % (t[i], *v[i].tolist(), int(f[i])) for i in range(len(t))).encode()


def cases(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = 3000
    t = np.sort(rng.uniform(0, 4000, n))
    v = rng.normal(0, 0.3, (n, 15))
    awkward = np.resize(np.array(AWKWARD), 4 * 15)
    v[:4] = rng.permutation(awkward).reshape(4, 15)
    v[4:54] = (np.round(rng.uniform(-5, 5, (50, 15)) * 1e6) + 0.5) / 1e6  # near halves
    v[54:60] *= 1e6  # whole digits in every group
    f = rng.integers(0, 64, n)
    f[7], f[8] = -7, 2**62
    return t, v, f


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rows_are_percent_formatting_to_the_byte(seed):
    t, v, f = cases(seed)
    want = by_percent(t, v, f)
    assert result.format_rows_numpy(t, v, f) == want
    assert result.format_rows(t, v, f) == want
    assert result.format_rows(t[:0], v[:0], f[:0]) == b""


@pytest.mark.skipif(result._kernels is None, reason="the C kernel is not built here")
@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=16, max_size=16),
    st.integers(-(2**63), 2**63 - 1),
)
def test_any_row_is_percent_formatting(numbers, flag):
    """Whatever the numbers (any float64, any int64 flags), the kernel writes what `%` does."""
    t = np.array(numbers[:1])
    v = np.array([numbers[1:]])
    f = np.array([flag], dtype=np.int64)
    assert result.format_rows(t, v, f) == by_percent(t, v, f)


def test_the_writer_writes_the_header_then_the_rows(tmp_path):
    t, v, f = cases(3)
    path = tmp_path / "frames.csv"
    result.write_frames_csv(path, t, v, f)
    text = path.read_bytes()
    header = b"t,s1x,s1y,s1z,s2x,s2y,s2z,s3x,s3y,s3z,s4x,s4y,s4z,s5x,s5y,s5z,flags\n"
    assert text == header + by_percent(t, v, f)
