"""A clip's clock on a take's clock: the map from take time to clip time that retiming makes.

The session page writes it into the document as ``Clip.time_map`` (the warp sampled: take_t[i]
-> source_t[i], web/src/ui/PeakTimelinePanel.tsx) whenever the peak timeline changes; playback and
export read it with straight lines between the samples, so the export covers the map's take_t
and no more. A clip that has a ``retiming`` (pairs and a method) but no time map yet gets one
here from its pairs: the warp's two ends pinned to the retiming's span (``start_s``/``end_s``,
the handles under the page's take track; None: the take's first and last frame) and the clip's
0 and duration (web/src/mocap/peakTimeline.ts warpKnots), ``smooth`` through them when asked,
else ``linear``. A ``dtw`` warp is the page's alignment: the page saves a linear stand-in map at
once and the dtw map when it has aligned (web/src/session/retiming.ts), and until then
``dtw_pending`` says the clip has no dtw timing to give.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from accmocap.errors import UserError

SAMPLE_HZ = 60.0  # a warp through pairs, sampled this often on the take's clock


def warp_knots(
    pairs: Sequence[Mapping[str, Any]], start_s: float, end_s: float, duration_s: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The pinned ends and the pairs strictly between them (peakTimeline.ts warpKnots)."""
    inside = sorted(
        (float(p["take_t"]), float(p["source_t"]))
        for p in pairs
        if start_s < float(p["take_t"]) < end_s and 0 < float(p["source_t"]) < duration_s
    )
    take_t = np.array([start_s, *(t for t, _ in inside), end_s], dtype=np.float64)
    source_t = np.array([0.0, *(s for _, s in inside), duration_s], dtype=np.float64)
    return take_t, source_t


def retiming_of(document: Mapping[str, Any], clip_id: str) -> Mapping[str, Any] | None:
    return next(
        (
            r
            for r in document.get("retiming") or []
            if r.get("clip") == clip_id
            and (r.get("pairs") or r.get("start_s") is not None or r.get("end_s") is not None)
        ),
        None,
    )


def dtw_pending(document: Mapping[str, Any], clip: Mapping[str, Any]) -> bool:
    """The clip is retimed by dtw on a take but its saved map is not the dtw's (the page's
    linear stand-in, or none yet): its timing is not the dtw's until the page has aligned."""
    tm = clip.get("time_map")
    dtw = any(
        r.get("clip") == clip.get("id")
        and r.get("method") == "dtw"
        and (not tm or r.get("take") == tm.get("take"))
        for r in document.get("retiming") or []
    )
    return dtw and (not tm or tm.get("method") != "dtw")


def retiming_span(
    retiming: Mapping[str, Any], take_span_s: tuple[float, float]
) -> tuple[float, float]:
    """The warp's span on the take's clock: the retiming's own ends where set, else the take's."""
    start = retiming.get("start_s")
    end = retiming.get("end_s")
    return (
        take_span_s[0] if start is None else float(start),
        take_span_s[1] if end is None else float(end),
    )


def clip_time_map(
    document: Mapping[str, Any],
    clip: Mapping[str, Any],
    take_span_s: tuple[float, float] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """(take_t, source_t) of the clip's map from take time to clip time, or None (the clip
    plays on its own clock). ``take_span_s``: the retimed take's first and last frame time,
    needed only for a clip with a retiming but no time map (whose own span, where set, wins)."""
    from accmocap.mocap.warp import evaluate_warp

    tm = clip.get("time_map")
    if tm and len(tm.get("take_t") or []) >= 2:
        take_t = np.asarray(tm["take_t"], dtype=np.float64)
        source_t = np.asarray(tm["source_t"], dtype=np.float64)
        if not (take_t[-1] > take_t[0]):
            raise UserError(f"the time map of clip {clip.get('name')!r} covers no time: retime it")
        return take_t, source_t
    retiming = retiming_of(document, str(clip.get("id")))
    if retiming is None or take_span_s is None:
        return None
    start, end = retiming_span(retiming, take_span_s)
    kt, ks = warp_knots(retiming["pairs"], start, end, float(clip.get("duration_s") or 0.0))
    if not (end > start and ks[-1] > 0):
        raise UserError("the retimed take or clip is too short to retime: retime another take")
    n = max(2, int(np.ceil((end - start) * SAMPLE_HZ)) + 1)
    take_t = np.union1d(np.linspace(start, end, n), kt)  # through every pair exactly
    method = "smooth" if retiming.get("method") == "smooth" else "linear"
    return take_t, evaluate_warp(method, kt, ks, take_t)
