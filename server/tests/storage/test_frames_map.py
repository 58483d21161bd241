"""frames.npz read as memory maps (a range of an hour's frames reads only its bytes) gives the
same arrays as reading it whole, for the worker's writer and for np.savez files."""

from __future__ import annotations

import numpy as np
from accmocap.storage.frames import FramesNpzWriter, load_frames_npz, map_frames_npz


def _frames(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    return np.cumsum(rng.uniform(0.015, 0.018, n)), rng.normal(size=(n, 15)), rng.integers(0, 9, n)


def test_the_writers_npz_maps_to_the_same_frames(tmp_path):
    t, v, f = _frames(5000)
    w = FramesNpzWriter(tmp_path / "frames.npz")
    for a in range(0, 5000, 1234):
        w(t[a : a + 1234], v[a : a + 1234], f[a : a + 1234])
    w.close()
    mt, mv, mf = map_frames_npz(tmp_path / "frames.npz")
    assert isinstance(mv, np.memmap)
    np.testing.assert_array_equal(mt, t)
    np.testing.assert_array_equal(mv[1000:1100], v[1000:1100])
    np.testing.assert_array_equal(mf, f)
    for got, want in zip((mt, mv, mf), load_frames_npz(tmp_path / "frames.npz"), strict=True):
        assert got.dtype == want.dtype and got.shape == want.shape


def test_savez_files_map_and_compressed_ones_load(tmp_path):
    t, v, f = _frames(300)
    np.savez(tmp_path / "plain.npz", t_s=t, values=v, flags=f)
    np.savez_compressed(tmp_path / "packed.npz", t_s=t, values=v, flags=f)
    for name in ("plain.npz", "packed.npz"):
        mt, mv, mf = map_frames_npz(tmp_path / name)
        np.testing.assert_array_equal(mv, v)
        np.testing.assert_array_equal(mt, t)
        np.testing.assert_array_equal(mf, f)
    empty = FramesNpzWriter(tmp_path / "empty.npz")
    empty.close()
    assert map_frames_npz(tmp_path / "empty.npz")[1].shape[0] == 0
