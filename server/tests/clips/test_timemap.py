"""The warp a clip with pairs but no time map is drawn through (accmocap.clips.timemap): its ends
are the retiming's span where the page set one, else the take's."""

from __future__ import annotations

import numpy as np
import pytest
from accmocap.clips.timemap import clip_time_map

CLIP = {"id": "c", "name": "slow.bvh", "duration_s": 10.0, "time_map": None}
PAIR = {"take_t": 4.0, "source_t": 6.0, "pinned": True}


def _doc(**span) -> dict:
    return {"retiming": [{"clip": "c", "take": "t", "pairs": [PAIR], "method": "linear", **span}]}


@pytest.mark.parametrize(
    ("span", "ends"),
    [
        ({}, (1.0, 9.0)),  # an old document: the take's first and last frame
        ({"start_s": None, "end_s": None}, (1.0, 9.0)),
        ({"start_s": 2.5, "end_s": 7.0}, (2.5, 7.0)),
    ],
)
def test_the_warp_runs_from_the_clips_first_frame_at_the_spans_start_to_its_last_at_the_end(
    span, ends
):
    take_t, source_t = clip_time_map(_doc(**span), CLIP, (1.0, 9.0))
    assert (take_t[0], take_t[-1]) == ends
    assert (source_t[0], source_t[-1]) == (0.0, 10.0)
    assert np.interp(4.0, take_t, source_t) == pytest.approx(6.0)  # through the pair
    assert np.all(np.diff(take_t) > 0) and np.all(np.diff(source_t) >= 0)


def test_a_span_alone_without_pairs_is_a_uniform_stretch_over_it():
    doc = {"retiming": [{"clip": "c", "take": "t", "pairs": [], "start_s": 2.0, "end_s": 6.0}]}
    take_t, source_t = clip_time_map(doc, CLIP, (1.0, 9.0))
    assert (take_t[0], take_t[-1]) == (2.0, 6.0)
    assert np.interp(4.0, take_t, source_t) == pytest.approx(5.0)
