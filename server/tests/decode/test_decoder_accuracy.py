"""The decoder reads static poses to a fraction of a degree on real sound cards, where the
paper's method is off by degrees (issue 3's targets; the full matrix is bench/decoder_accuracy.py)."""

from __future__ import annotations

import pytest
from accmocap.decode import decode_file
from accmocap.decode.paper import decode_paper_file

from .helpers import fixture, simulate, still_errors_deg


@pytest.mark.parametrize(
    "name", ["static_ideal_48k", "static_usb_48k", "static_mp3_22k", "static_lowrate_8k"]
)
def test_fixture_static_poses_within_a_third_of_a_degree(name):
    wav, truth, meta = fixture(name)
    err = still_errors_deg(decode_file(wav), truth, meta)
    assert err.mean() <= 0.3, f"{name}: mean {err.mean():.3f} deg"
    assert err.max() <= 1.0, f"{name}: max {err.max():.3f} deg"


@pytest.mark.parametrize(
    "profile,overrides",
    [
        ("usb", {"hp_hz": 25, "hp_order": 2}),
        ("lowrate", {"hp_hz": 25, "hp_order": 2}),
        ("usb", {"hp_hz": 20, "hp_order": 2, "sample_rate": 96000}),
        ("laptop", {"clock_offset": -0.08}),
    ],
)
def test_hard_cards_stay_accurate_where_the_paper_fails(tmp_path, profile, overrides):
    wav, truth, meta = simulate(
        tmp_path, "c", motion="static", profile=profile, duration_s=8, seed=11, overrides=overrides
    )
    ours = still_errors_deg(decode_file(wav), truth, meta)
    paper = still_errors_deg(decode_paper_file(wav), truth, meta)
    assert ours.mean() <= 0.3 and ours.max() <= 1.0, (ours.mean(), ours.max())
    assert paper.mean() > 5 * ours.mean()
