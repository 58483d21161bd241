"""The per-cycle C kernels (issue 9 item 8) give the numpy path's numbers to the bit: edges,
slot levels and centres, re-anchoring and the periods' sliding median. The numpy path stays the
reference (and what a machine without a compiler runs)."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf
from accmocap.decode import slots as slots_mod
from accmocap.decode import sync as sync_mod
from accmocap.decode.sync import Cycles, assemble_cycles, find_edges, slot_bounds

from .helpers import fixture

pytestmark = pytest.mark.skipif(sync_mod._kernels is None, reason="the C kernel is not built here")


def numpy_only(monkeypatch, fn, *args):
    with monkeypatch.context() as m:
        m.setattr(sync_mod, "_kernels", None)
        m.setattr(slots_mod, "_kernels", None)
        return fn(*args)


def same_edges(a, b) -> bool:
    return (
        np.array_equal(a.pos, b.pos)
        and np.array_equal(a.rising, b.rising)
        and np.array_equal(a.step, b.step)
        and a.rising.dtype == b.rising.dtype == bool
    )


def syncs():
    """Real sync channels (three sound cards) and noisy, glitchy, clipped ones."""
    out = []
    for name in ("faults_laptop_44k", "static_lowrate_8k", "walk_slow_mp3_22k"):
        audio, fs = sf.read(fixture(name)[0], dtype="float32")
        y = audio[:, 1]
        out.append((y, fs))
    rng = np.random.default_rng(4)
    y, fs = out[0]
    noisy = (y + rng.normal(0, 0.05, y.size)).astype(np.float32)
    glitchy = y.copy()
    glitchy[rng.integers(0, y.size, 300)] *= -3.0  # spikes: runs split, minimum separation
    flat = np.clip(y, -0.1, 0.1).astype(np.float32)  # plateaus: no crossing inside a window
    out += [
        (noisy, fs),
        (glitchy, fs),
        (flat, fs),
        (rng.normal(0, 0.3, 5000).astype(np.float32), fs),
    ]
    return out


@pytest.mark.parametrize("case", range(7))
def test_edges_equal_the_numpy_path(monkeypatch, case):
    y, fs = syncs()[case]
    swing = sync_mod.sync_swing(y)
    for min_sep in (2, int(0.25 * fs / 60 / 2), 400):
        for start, stop in ((0, y.size), (1, 30_001), (12_345, 12_345 + 8 * 2 + 2)):
            part = y[start:stop]
            fast = find_edges(part, swing, min_sep)
            slow = numpy_only(monkeypatch, find_edges, part, swing, min_sep)
            assert same_edges(fast, slow)
    assert fast.pos.size == 0 or case == 6  # the shortest piece holds no edge
    assert find_edges(y, swing, 2).pos.size > (100 if case < 6 else 0)


def cycles_of(name: str):
    """A fixture's restored data channel and its cycles, as the decoder finds them."""
    from accmocap.decode.analysis import analyse
    from accmocap.decode.restore import BlockRestorer

    audio, fs = sf.read(fixture(name)[0], dtype="float32")
    a = analyse(audio[: int(6 * fs)], fs)
    y = np.ascontiguousarray(a.sync_sign * audio[:, a.sync_channel], dtype=np.float32)
    x = BlockRestorer(a.coupling, fs, a.data_sign).process(audio, a.data_channel)
    edges = find_edges(y, a.sync_swing_fs, max(2, int(0.25 * a.fs_per_cycle / 2)))
    cycles, _, _ = assemble_cycles(edges, period_hint=a.fs_per_cycle)
    return x, cycles


@pytest.mark.parametrize("name", ["faults_laptop_44k", "static_lowrate_8k", "static_usb_48k"])
def test_slot_levels_and_centres_equal_the_numpy_path(monkeypatch, name):
    x, c = cycles_of(name)
    assert c.fall.size > 100
    want_levels, want_centres = slots_mod.slot_levels(x, slot_bounds(c))
    levels, centres = slots_mod.cycle_levels(x, c.fall, c.rise, c.next_fall)
    assert np.array_equal(levels, want_levels) and np.array_equal(centres, want_centres)
    none, centres_only = slots_mod.cycle_levels(None, c.fall, c.rise, c.next_fall)
    assert none is None and np.array_equal(centres_only, want_centres)
    slow = numpy_only(monkeypatch, slots_mod.cycle_levels, x, c.fall, c.rise, c.next_fall)
    assert np.array_equal(slow[0], want_levels)
    # windows that run off the buffer's end, and a buffer that ends inside the last cycle
    end = int(c.next_fall[-3]) + 1
    cut = slots_mod.cycle_levels(x[:end], c.fall, c.rise, c.next_fall)[0]
    assert np.array_equal(cut, slots_mod.slot_levels(x[:end], slot_bounds(c))[0])
    # long windows (a slow cycle at a high rate): numpy's pairwise sums of over 128 terms
    stretch = Cycles(c.fall * 9.3, c.rise * 9.3, c.next_fall * 9.3, c.swing)
    big = np.repeat(x, 10)
    wide = slots_mod.cycle_levels(big, stretch.fall, stretch.rise, stretch.next_fall)[0]
    assert np.array_equal(wide, slots_mod.slot_levels(big, slot_bounds(stretch))[0])


@pytest.mark.parametrize("order", [0, 1, 2])
def test_reanchoring_equals_the_numpy_path(monkeypatch, order):
    x, c = cycles_of("faults_laptop_44k")
    levels, centres = slots_mod.slot_levels(x, slot_bounds(c))
    rng = np.random.default_rng(order)
    contiguous = rng.random(c.fall.size) > 0.1  # gaps here and there, some back to back
    fast = slots_mod.reanchor(levels, centres, contiguous, order)
    slow = numpy_only(monkeypatch, slots_mod.reanchor, levels, centres, contiguous, order)
    for a, b in zip(fast, slow, strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    assert np.isnan(fast[0][~fast[1]]).all() and not np.isnan(fast[0][fast[1]]).any()


def test_the_period_medians_equal_numpy(monkeypatch):
    """assemble_cycles' sliding median of the periods, with and without a history (NaN-padded)."""
    for name in ("faults_laptop_44k", "walk_slow_mp3_22k"):
        audio, fs = sf.read(fixture(name)[0], dtype="float32")
        y = audio[:, 1]
        edges = find_edges(y, sync_mod.sync_swing(y), max(2, int(fs / 60 / 8 * 0.8)))
        for history in (None, np.zeros(0), np.array([800.0, 801.5]), np.full(20, 799.0)):
            fast = assemble_cycles(edges, period_hint=800.0, history=history)
            slow = numpy_only(monkeypatch, assemble_cycles, edges, 800.0, history)
            for a, b in zip(
                (fast[0].fall, fast[0].swing, fast[1], fast[2]),
                (slow[0].fall, slow[0].swing, slow[1], slow[2]),
                strict=True,
            ):
                assert np.array_equal(a, b)
    from accmocap.decode import _kernels

    padded = np.array([np.nan, 3.0, 1.0, 2.0, 5.0, 4.0, 4.0, np.nan, 1.0])
    for k in (1, 2, 3, 4):
        out = np.full(padded.size - k + 1, -1.0)
        _kernels.window_medians(padded, k, 1, out)
        want = np.median(np.lib.stride_tricks.sliding_window_view(padded, k), axis=1)
        assert out[0] == -1.0 and np.array_equal(out[1:], want[1:], equal_nan=True)
