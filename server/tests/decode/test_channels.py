"""Swapped and inverted channels are found from the signal itself and reported (DESIGN.md 1)."""

from __future__ import annotations

import pytest
from accmocap.board_profile import default_board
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
    # with the board's profile (the simulator's default board) the data polarity is told from
    # the board; without one it is taken as the sync's (one codec path inverts both or neither)
    for board in (default_board(), None):
        result = decode_file(wav, board=board)
        r = result.report
        assert r["swapped_channels"] is bool(swap)
        # invert_* act on the board's outputs before any swap: left the multiplexer, right the sync
        assert r["sync_polarity"] == ("inverted" if invert_right else "normal")
        if board is not None:
            assert r["data_polarity"] == ("inverted" if invert_left else "normal")
            assert r["data_polarity_from"] == "board profile"
        else:
            assert r["data_polarity"] == r["sync_polarity"]
            assert r["data_polarity_from"] == "sync polarity"
        assert r["start_edge"]["decided_by"] == "motion"
        err = still_errors_deg(result, truth, meta)
        assert err.mean() < 0.3 and err.max() < 1.0
