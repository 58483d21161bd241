"""Swapped and inverted channels are found from the signal itself and reported (DESIGN.md 1)."""

from __future__ import annotations

import pytest
from accmocap.decode import decode_file

from .helpers import simulate, still_errors_deg


@pytest.mark.parametrize("swap", [0, 1])
@pytest.mark.parametrize("invert_left", [0, 1])
@pytest.mark.parametrize("invert_right", [0, 1])
def test_every_wiring_is_recognised_and_decodes(tmp_path, swap, invert_left, invert_right):
    overrides = {"swap": swap, "invert_left": invert_left, "invert_right": invert_right}
    wav, truth, meta = simulate(
        tmp_path, "w", motion="static", profile="laptop", duration_s=5, seed=3, overrides=overrides
    )
    result = decode_file(wav)
    r = result.report
    assert r["swapped_channels"] is bool(swap)
    # invert_* act on the board's outputs before any swap: left is the multiplexer, right the sync
    assert r["data_polarity"] == ("inverted" if invert_left else "normal")
    assert r["sync_polarity"] == ("inverted" if invert_right else "normal")
    err = still_errors_deg(result, truth, meta)
    assert err.mean() < 0.3 and err.max() < 1.0
