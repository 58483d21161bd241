"""Writes the retiming vectors: mocap.accel_curves, mocap.peaks, mocap.warp, mocap.propose_pairs,
mocap.dtw, mocap.dtw_polish, mocap.dtw_span, mocap.cubic_spline, mocap.auto_pairs,
mocap.turn_curves, retime.source_clock.

Expected values from accmocap.mocap.peaks / warp / pairs / dtw / dtw_polish / dtw_span (DESIGN.md section 2 item 6).
Run from the repository root: `.venv/bin/python shared/vectors/generate_retime.py`.
Deterministic (seeded), so re-running it changes nothing unless the maths changed.
"""

from __future__ import annotations

import generate_mocap
import numpy as np
from accmocap.mocap import dtw as dtw_maths
from accmocap.mocap.pairs import merge_pins, propose_pairs
from accmocap.mocap.peaks import (
    PeakSettings,
    bone_specific_force_g,
    find_curve_peaks,
    point_accel_magnitude_mps2,
    point_specific_force_g,
    sensor_curve_g,
    turn_curve,
)
from accmocap.mocap.warp import linear_warp, smooth_warp, through_ends

GENERATOR = "shared/vectors/generate_retime.py"


def write(kind: str, name: str, description: str, inp: dict, expected: dict) -> None:
    """generate_mocap's writer (same format), naming this script as the generator."""
    generate_mocap.write(kind, name, description, inp, expected, generator=GENERATOR)


def bumps(
    t: np.ndarray, centres: list[float], widths: list[float], heights: list[float]
) -> np.ndarray:
    out = np.zeros_like(t)
    for c, w, h in zip(centres, widths, heights, strict=True):
        out += h * np.exp(-0.5 * ((t - c) / w) ** 2)
    return out


def accel_curves(rng: np.random.Generator) -> None:
    fs = 30.0
    t = np.arange(40) / fs
    # a point swinging on a 0.4 m arc and rising: centripetal and tangential acceleration
    ang = 0.8 * np.sin(2 * np.pi * 0.9 * t)
    p = np.column_stack([0.4 * np.sin(ang), 0.1 * t, 1.2 - 0.4 * np.cos(ang) + 0.05 * t**2])
    a = rng.normal(size=(40, 3)) * 0.3 + [0.0, 0.0, -1.0]
    write(
        "mocap.accel_curves",
        "swing",
        "A sensor's |a| - 1 from readings in g; a swinging point's |d2x/dt2| (m/s2) and specific "
        "force |d2x/dt2 - g| / g at 30 fps (central differences, ends repeated).",
        {"a_g": a, "p_m": p, "frame_hz": fs},
        {
            "sensor_g": sensor_curve_g(a),
            "accel_mps2": point_accel_magnitude_mps2(p, fs),
            "specific_force_g": point_specific_force_g(p, fs),
        },
    )


def _peaks_case(name: str, description: str, x: np.ndarray, fs: float, s: PeakSettings) -> None:
    pk = find_curve_peaks(x, fs, settings=s)
    write(
        "mocap.peaks",
        name,
        description,
        {
            "x": x,
            "frame_hz": fs,
            "smooth_hz": s.smooth_hz,
            "min_spacing_s": s.min_spacing_s,
            "noise_factor": s.noise_factor,
            "relative_prominence": s.relative_prominence,
            "min_prominence": s.min_prominence,
        },
        {
            "index": pk.index,
            "t_s": pk.t_s,
            "height": pk.height,
            "prominence": pk.prominence,
            "noise_floor": pk.noise_floor,
            "threshold": pk.threshold,
        },
    )


def peaks(rng: np.random.Generator) -> None:
    fs = 59.7
    t = np.arange(360) / fs
    x = bumps(
        t,
        [0.7, 1.1, 1.25, 2.3, 3.0, 3.6, 4.4, 5.2],
        [0.05, 0.04, 0.03, 0.08, 0.05, 0.2, 0.04, 0.06],
        [0.6, 0.3, 0.5, 0.9, 0.08, 0.4, -0.5, 0.7],
    )
    x += 0.01 * rng.normal(size=t.size)
    _peaks_case(
        "sensor_take",
        "A take's |a| - 1 at 59.7 Hz: eight bumps (two 0.15 s apart: the higher wins at 0.2 s "
        "spacing; one too small for 8 % of the range; a dip), 0.01 g of noise.",
        x,
        fs,
        PeakSettings(),
    )
    _peaks_case(
        "close_peaks_kept",
        "The same take with 0.1 s spacing and no smoothing: both close peaks are kept.",
        x,
        fs,
        PeakSettings(smooth_hz=0.0, min_spacing_s=0.1),
    )
    noise = 0.02 * rng.normal(size=300)
    _peaks_case(
        "noise_only",
        "Noise alone (0.02 g): the noise floor keeps every wiggle out (no peaks).",
        noise,
        60.0,
        PeakSettings(),
    )
    plateau = np.concatenate(
        [
            np.zeros(10),
            np.linspace(0, 1, 6),
            np.ones(5),
            np.linspace(1, 0, 6),
            np.zeros(8),
            [0.4, 0.4],
            np.zeros(10),
        ]
    )
    _peaks_case(
        "plateaus",
        "Flat tops at 30 Hz without smoothing: a peak sits at the middle of its plateau "
        "(rounded down), as scipy.signal.find_peaks does.",
        plateau,
        30.0,
        PeakSettings(smooth_hz=0.0, min_spacing_s=0.1, relative_prominence=0.0),
    )


def warp(rng: np.random.Generator) -> None:
    kt = [0.3, 1.0, 1.4, 2.9, 3.1, 5.0]
    ks = [0.0, 2.5, 2.7, 6.0, 7.9, 12.0]
    t = np.concatenate([[0.0, 0.3, 1.0, 5.0, 6.0], np.sort(rng.uniform(0.3, 5.0, size=30))])
    write(
        "mocap.warp",
        "six_knots",
        "Take -> source time through six knots (pinned ends 0.3 s and 5 s) with uneven speeds: "
        "piecewise linear and monotone cubic (PCHIP), ends held outside.",
        {"take_t": kt, "source_t": ks, "t": t},
        {"linear": linear_warp(kt, ks, t), "smooth": smooth_warp(kt, ks, t)},
    )
    write(
        "mocap.warp",
        "two_knots",
        "Only the pinned ends: both warps are the uniform stretch.",
        {"take_t": [1.0, 3.0], "source_t": [0.0, 6.0], "t": [0.5, 1.0, 1.7, 3.0, 4.0]},
        {
            "linear": linear_warp([1.0, 3.0], [0.0, 6.0], [0.5, 1.0, 1.7, 3.0, 4.0]),
            "smooth": smooth_warp([1.0, 3.0], [0.0, 6.0], [0.5, 1.0, 1.7, 3.0, 4.0]),
        },
    )


def pairs(rng: np.random.Generator) -> None:
    take_t = np.sort(rng.uniform(0, 10, size=18))
    take_p = rng.uniform(0.1, 1.0, size=18)
    # the animation's peaks: most of the take's, shifted a little, some missing, some extra
    keep = rng.uniform(size=18) > 0.2
    anim_t = np.sort(
        np.concatenate(
            [take_t[keep] + rng.normal(scale=0.08, size=keep.sum()), rng.uniform(0, 10, size=4)]
        )
    )
    anim_p = rng.uniform(0.1, 1.0, size=anim_t.size)
    tol = 0.25
    pr = propose_pairs(take_t, take_p, anim_t, anim_p, tol)
    pins = [(float(take_t[5]), float(anim_t[7])), (8.0, 8.3)]
    proposed = [(float(take_t[i]), float(anim_t[j])) for i, j in pr]
    merged = merge_pins(proposed, pins, 0.1)
    write(
        "mocap.propose_pairs",
        "shifted_missing_extra",
        "18 take peaks, the animation's near most of them (0.08 s jitter) plus 4 strays: the "
        "non-crossing pairing with the best score at 0.25 s tolerance; then two pins (one "
        "crossing proposals) override it with a 0.1 s gap.",
        {
            "take_t": take_t,
            "take_prominence": take_p,
            "anim_t": anim_t,
            "anim_prominence": anim_p,
            "tolerance_s": tol,
            "pins": pins,
            "min_gap_s": 0.1,
        },
        {
            "take_index": [i for i, _ in pr],
            "anim_index": [j for _, j in pr],
            "merged_take_t": [m[0] for m in merged],
            "merged_source_t": [m[1] for m in merged],
            "merged_pinned": [m[2] for m in merged],
        },
    )


def _dtw_case(
    name: str,
    description: str,
    rng: np.random.Generator,
    pins: list,
    latest_end_s: float | None = None,
) -> None:
    """A clip of two bumpy curves on its own clock (30 keys/s), a take showing it through a
    drifting warp (with noise), the current warp a uniform stretch with wrong ends; the clip
    'resynthesised' under a warp is its curve interpolated at the source times."""
    fs = 59.7
    t = np.arange(300) / fs
    S = 6.0
    clip_t = np.arange(int(S * 30) + 1) / 30.0
    clip = np.stack(
        [
            bumps(
                clip_t, [0.6, 1.5, 2.2, 3.3, 4.1, 5.2], [0.12] * 6, [0.8, 0.5, 0.9, 0.4, 0.7, 0.6]
            ),
            bumps(
                clip_t, [1.0, 1.9, 2.8, 3.7, 4.6, 5.6], [0.15] * 6, [0.5, 0.7, 0.4, 0.8, 0.5, 0.6]
            ),
        ],
        axis=1,
    )

    def shown(src: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(src, clip_t, clip[:, j]) for j in range(2)])

    # the truth: from 0.5 s to 4.5 s on the take's clock, a pace drifting by 25 %
    u = np.clip((t - 0.5) / 4.0, 0.0, 1.0)
    s_true = S * (u + 0.25 * np.sin(2 * np.pi * u) / (2 * np.pi))
    measured = shown(s_true) + 0.01 * rng.normal(size=(len(t), 2))
    source_t = np.clip((t - 0.6) / 3.7 * S, 0.0, S)  # the current warp: a uniform stretch
    synthesised = shown(source_t)
    band_s, penalty = 0.6, dtw_maths.STEP_PENALTY
    band = dtw_maths._band_rows(t, band_s)
    pin_rows = [(dtw_maths.grid_row(t, pt), ps) for pt, ps in pins]
    step = penalty * (float(np.mean(np.abs(measured))) + 1e-9)
    anchors = []
    for r, s_ in pin_rows:
        col = int(np.clip(np.searchsorted(source_t, s_), 0, len(t) - 1))
        anchors.append([r, int(np.clip(col - r, -band, band))])
    offset = dtw_maths.banded_dtw(measured, synthesised, band, [tuple(a) for a in anchors], step)
    end_row = None if latest_end_s is None else dtw_maths.grid_row(t, latest_end_s)
    one, r0, r1 = dtw_maths.dtw_pass(
        t,
        measured,
        synthesised,
        source_t,
        S,
        pin_rows,
        band,
        step,
        dtw_maths.SMOOTH_HZ,
        (None, end_row),
    )
    kt, ks, _ = dtw_maths.dtw_warp_from_curves(
        t, measured, synthesised, source_t, S, pins, band_s, latest_end_s=latest_end_s
    )
    kt2, ks2, passes = dtw_maths.dtw_warp_from_curves(
        t,
        measured,
        synthesised,
        source_t,
        S,
        pins,
        band_s,
        resynthesise=shown,
        latest_end_s=latest_end_s,
    )
    write(
        "mocap.dtw",
        name,
        description,
        {
            "t": t,
            "measured": measured.T,
            "synthesised": synthesised.T,
            "source_t": source_t,
            "duration_s": S,
            "pins": pins,
            "band_s": band_s,
            "band": band,
            "anchors": anchors,
            "step_penalty": step,
            "pin_rows": [[r, s_] for r, s_ in pin_rows],
            "smooth_hz": dtw_maths.SMOOTH_HZ,
            "clip_t": clip_t,
            "clip": clip.T,
            "latest_end_s": latest_end_s,
            "latest_end_row": end_row,
        },
        {
            "offset": offset,
            "pass_source_t": one,
            "pass_r0": r0,
            "pass_r1": r1,
            "knots_take_t": kt,
            "knots_source_t": ks,
            "settled_take_t": kt2,
            "settled_source_t": ks2,
            "passes": passes,
        },
    )


def dtw(rng: np.random.Generator) -> None:
    _dtw_case(
        "drifting_pace",
        "A 6 s clip of two curves shown by a take from 0.5 to 4.5 s at a pace drifting by 25 %, "
        "the current warp a uniform stretch from 0.6 to 4.3 s: banded DTW (0.6 s band, free "
        "ends), one pass smoothed to a monotone warp, its knots; then passes under the clip "
        "resynthesised (interpolated) until the warp settles.",
        rng,
        [],
    )
    _dtw_case(
        "one_pin",
        "The same with a pin (2.5 s on the take's clock shows 3.1 s of the clip): the warp "
        "passes through it exactly.",
        rng,
        [(2.5, 3.1)],
    )
    _dtw_case(
        "latest_end",
        "The first case with the clip bound to end by 4.1 s on the take's clock (where a take "
        "goes still after its motion): the warp reaches the clip's last frame there at the "
        "latest, pass after pass.",
        rng,
        [],
        latest_end_s=4.1,
    )


def _polish_clip() -> tuple[np.ndarray, np.ndarray]:
    clip_t = np.arange(int(6.0 * 30) + 1) / 30.0
    clip = np.stack(
        [
            bumps(
                clip_t, [0.6, 1.5, 2.2, 3.3, 4.1, 5.2], [0.12] * 6, [0.8, 0.5, 0.9, 0.4, 0.7, 0.6]
            ),
            bumps(
                clip_t, [1.0, 1.9, 2.8, 3.7, 4.6, 5.6], [0.15] * 6, [0.5, 0.7, 0.4, 0.8, 0.5, 0.6]
            ),
        ],
        axis=1,
    )
    return clip_t, clip


def polish_shown(
    t: np.ndarray, src: np.ndarray, clip_t: np.ndarray, clip: np.ndarray, pace: float
) -> np.ndarray:
    """The vectors' stand-in for resynthesis: the clip's curves at the source times, scaled by
    the square of the warp's speed against `pace` (a slowed clip's accelerations shrink with the
    square of the slow-down), times 2 so that the soft clip bites."""
    speed2 = (np.gradient(src, t) / pace) ** 2
    return np.column_stack([2.0 * np.interp(src, clip_t, clip[:, j]) * speed2 for j in range(2)])


def dtw_polish(rng: np.random.Generator) -> None:
    """mocap.dtw_polish: the whole dtw warp of `accmocap retime` from one start."""
    from accmocap.mocap.dtw_polish import polished_warp_from_curves

    fs, S = 59.7, 6.0
    t = np.arange(330) / fs
    clip_t, clip = _polish_clip()
    pace = S / 4.0
    # the truth: from 0.5 s to 4.5 s on the take's clock, easing in and out, a drifting pace
    u = np.clip((t - 0.5) / 4.0, 0.0, 1.0)
    s_true = S * (u + 0.12 * np.sin(2 * np.pi * u) / (2 * np.pi))
    measured = polish_shown(t, s_true, clip_t, clip, pace) + 0.01 * rng.normal(size=(len(t), 2))
    source_t = np.clip((t - 0.6) / 3.7 * S, 0.0, S)  # the warp to start from: a uniform stretch
    # ... or the truth run 0.5 s ahead about 2.5 s and stalled after (what saturated sensors
    # led the passes into on the bench): the polish alone stays there, a bridge leaves it
    ahead = 0.5 * np.exp(-0.5 * ((t - 2.5) / 0.25) ** 2)
    stalled = np.maximum.accumulate(np.clip(np.interp(t + ahead, t, s_true), 0.0, S))
    cases = [
        (
            "free",
            "no pins, free ends: coarse envelope warp, DTW passes, polish, pace at the ends",
            [],
            None,
            None,
        ),
        (
            "bounded",
            "the clip bound to start after 0.45 s and end by 4.4 s (a take still outside)",
            [],
            0.45,
            4.4,
        ),
        (
            "one_pin",
            "a pin (2.5 s shows 3.1 s): DTW passes only, through the pin",
            [(2.5, 3.1)],
            None,
            None,
        ),
        (
            "stall",
            "from a warp run 0.5 s ahead about 2.5 s and stalled after: a bridge over the stall",
            [],
            None,
            None,
        ),
        (
            "eased",
            "the clip moving at both ends: each end eased from (to) rest (half a key past the end) "
            "where that matches better",
            [],
            None,
            None,
        ),
    ]
    for name, what, pins, lo, hi in cases:
        start = stalled if name == "stall" else source_t
        eases = (True, True) if name == "eased" else (False, False)
        kt, ks, passes = polished_warp_from_curves(
            t,
            measured,
            start,
            S,
            pins,
            lambda s_: polish_shown(t, s_, clip_t, clip, pace),
            earliest_start_s=lo,
            latest_end_s=hi,
            eases=eases,
            rest_beyond_s=0.5 / 30 if any(eases) else 0.0,
        )
        extra = {"eases": list(eases), "rest_beyond_s": 0.5 / 30} if any(eases) else {}
        write(
            "mocap.dtw_polish",
            name,
            "The dtw warp as `accmocap retime` makes it from one start (dtw_polish: soft clip, "
            "envelope warp, DTW passes until it settles, polish by local shifts, bridges over stalls, "
            "pace at the ends) "
            "on a 6 s clip of two curves shown by a take from 0.5 to 4.5 s, its curves scaled by "
            f"the warp's speed squared; {what}.",
            {
                "t": t,
                "measured": measured.T,
                "source_t": start,
                "duration_s": S,
                "pins": pins,
                "clip_t": clip_t,
                "clip": clip.T,
                "pace": pace,
                "earliest_start_s": lo,
                "latest_end_s": hi,
                **extra,
            },
            {"knots_take_t": kt, "knots_source_t": ks, "passes": passes},
        )


def dtw_span(rng: np.random.Generator) -> None:
    """mocap.dtw_span: the whole dtw of `accmocap retime` (spans, still ends, several starts)."""
    from accmocap.mocap.dtw_span import dtw_from_curves

    fs, S = 59.7, 6.0
    t = np.arange(420) / fs
    clip_t = np.arange(int(S * 30) + 1) / 30.0
    clip = np.stack(
        [
            bumps(
                clip_t, [0.15, 1.5, 2.2, 3.3, 4.1, 5.85], [0.12] * 6, [0.8, 0.5, 0.9, 0.4, 0.7, 0.6]
            ),
            bumps(
                clip_t, [1.0, 1.9, 2.8, 3.7, 4.6, 5.6], [0.15] * 6, [0.5, 0.7, 0.4, 0.8, 0.5, 0.6]
            ),
        ],
        axis=1,
    )
    pace = S / 4.0
    # the truth: the take still until 0.8 s and after 4.8 s, a drifting pace between
    u = np.clip((t - 0.8) / 4.0, 0.0, 1.0)
    s_true = S * (u + 0.12 * np.sin(2 * np.pi * u) / (2 * np.pi))
    measured = polish_shown(t, s_true, clip_t, clip, pace) + 0.001 * rng.normal(size=(len(t), 2))
    # ... and a take that eases in from its first frame and out by 5 s (dtw_polish.eased_integral)
    from accmocap.mocap.dtw_polish import eased_integral

    v = S / 4.0
    eased = np.where(t < 2.5, v * eased_integral(t), S - v * eased_integral(5.0 - t))
    eased_measured = polish_shown(t, eased, clip_t, clip, pace) + 0.001 * rng.normal(
        size=(len(t), 2)
    )
    for name, what, pins in (
        ("free", "no pins", []),
        ("one_pin", "a pin (2.9 s shows 3.2 s of the clip): through it", [(2.9, 3.2)]),
        (
            "eased",
            "no pins, the take moving from its start to 5 s, easing in and out over 1 s, the clip "
            "moving at both ends: eased starts and ends tried",
            [],
        ),
    ):
        eases = (True, True) if name == "eased" else (False, False)
        m = eased_measured if name == "eased" else measured
        r = dtw_from_curves(
            t,
            m,
            S,
            pins,
            lambda s_: polish_shown(t, s_, clip_t, clip, pace),
            clip,
            30.0,
            eases=eases,
            rest_beyond_s=0.5 / 30 if any(eases) else 0.0,
        )
        lo, hi = r["ends"]
        write(
            "mocap.dtw_span",
            name,
            "The whole dtw of `accmocap retime` from curves (dtw_span.dtw_from_curves: spans by "
            "pattern searches on activity envelopes, still ends, the take's motion as one more "
            "start, dtw_polish from each, the best kept) on a 6 s clip of two curves shown by a "
            "7 s take from 0.8 to 4.8 s (still outside), its curves scaled by the warp's speed "
            f"squared; {what}.",
            {
                "t": t,
                "measured": m.T,
                "duration_s": S,
                "pins": pins,
                "clip_t": clip_t,
                "clip": clip.T,
                "pace": pace,
                "key_hz": 30.0,
                **({"eases": list(eases), "rest_beyond_s": 0.5 / 30} if any(eases) else {}),
            },
            {
                "knots_take_t": r["take_t"],
                "knots_source_t": r["source_t"],
                "passes": r["passes"],
                "spans": [list(x) for x in r["spans"]],
                "earliest_start_row": -1 if lo is None else lo,
                "latest_end_row": -1 if hi is None else hi,
                "span": list(r["span"]),
            },
        )


def auto_pairs(rng: np.random.Generator) -> None:
    """mocap.auto_pairs: the pairs `accmocap retime` proposes itself (retime.auto_pairs_from),
    which its dtw, and the page's, start from."""
    from accmocap.mocap.dtw_polish import soft_clip
    from accmocap.retime.retime import auto_pairs_from

    fs, S = 59.7, 6.0
    t = np.arange(420) / fs
    clip_t, clip = _polish_clip()
    pace = S / 4.0
    u = np.clip((t - 0.8) / 4.0, 0.0, 1.0)
    s_true = S * (u + 0.12 * np.sin(2 * np.pi * u) / (2 * np.pi))
    measured = soft_clip(polish_shown(t, s_true, clip_t, clip, pace)) + 0.002 * rng.normal(
        size=(len(t), 2)
    )
    start, end = 0.75, 4.9
    placed = S * u  # a dense warp: the uniform stretch over the take's motion
    for name, what, pins, by in (
        ("free", "no pins, two rounds under the linear warp through the span's ends", [], None),
        (
            "one_pin",
            "a pin (2.9 s shows 3.2 s of the clip), kept, the proposals around it",
            [(2.9, 3.2)],
            None,
        ),
        ("placed_by", "no pins, one round placed by a dense warp (the stretch)", [], placed),
    ):
        pairs = auto_pairs_from(
            t,
            measured,
            lambda src: soft_clip(polish_shown(t, src, clip_t, clip, pace)),
            fs,
            S,
            start,
            end,
            pins,
            by,
        )
        write(
            "mocap.auto_pairs",
            name,
            "The pairs `accmocap retime` proposes itself over curves (retime.auto_pairs_from): "
            "the peaks of the take's curves and of the clip's shown under the warp, summed over "
            "two pairs, inside the span (0.75–4.9 s of a 7 s take), paired in order; "
            f"{what}.",
            {
                "t": t,
                "measured": measured.T,
                "rate_hz": fs,
                "duration_s": S,
                "start_s": start,
                "end_s": end,
                "pins": pins,
                "placed_by": None if by is None else by,
                "clip_t": clip_t,
                "clip": clip.T,
                "pace": pace,
            },
            {
                "take_t": [p[0] for p in pairs],
                "source_t": [p[1] for p in pairs],
                "pinned": [p[2] for p in pairs],
            },
        )


def cubic_spline(rng: np.random.Generator) -> None:
    """mocap.cubic_spline: scipy's not-a-knot cubic spline through samples at a uniform rate
    (what accmocap.retime interpolates a clip's key points with), queried inside and outside."""
    from scipy.interpolate import CubicSpline

    for name, n, cols, rate in (("keys", 40, 6, 30.0), ("four", 4, 3, 24.0), ("three", 3, 2, 30.0)):
        y = np.cumsum(rng.normal(size=(n, cols)), axis=0) * 0.05
        T = (n - 1) / rate
        x = np.concatenate([[-0.1, 0.0], rng.uniform(0.0, T, 25), [T, T + 0.2]])
        key_t = np.arange(n) / rate
        write(
            "mocap.cubic_spline",
            name,
            f"{n} samples of {cols} channels at {rate:g} Hz (rows), the not-a-knot cubic spline "
            "(scipy CubicSpline's default) at times inside and outside (held at the ends).",
            {"y": y, "rate_hz": rate, "x": x},
            {"values": CubicSpline(key_t, y, axis=0)(np.clip(x, 0.0, T))},
        )


def turn_curves(rng: np.random.Generator) -> None:
    """mocap.turn_curves: a shin swinging about its knee (a pendulum tilting), the specific
    force of its mid-point in the bone's frame, and the turn curve of that and of a sensor's
    readings (the same force under a mounting rotation, with noise)."""
    fs = 60.0
    t = np.arange(150) / fs
    ang = 0.7 * np.sin(2 * np.pi * 0.8 * t) + 0.2 * t  # about global x
    c, s_ = np.cos(ang), np.sin(ang)
    R = np.zeros((len(t), 3, 3))  # global <- bone: bone x points down the shin
    R[:, 0, 0] = 1.0
    R[:, 1, 1], R[:, 1, 2], R[:, 2, 1], R[:, 2, 2] = c, -s_, s_, c
    R = R @ np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    knee = np.column_stack([0.02 * t, np.zeros_like(t), 0.5 + 0.01 * np.sin(3 * t)])
    p = knee + 0.2 * R[:, :, 0]
    f_bone = bone_specific_force_g(p, R, fs)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))  # a mounting: sensor <- bone
    a = f_bone @ q.T + 0.002 * rng.normal(size=f_bone.shape)
    turn_hz, smooth_hz = 1.5, 6.0
    write(
        "mocap.turn_curves",
        "swinging_shin",
        "A shin swinging about its knee at 60 Hz: its mid-point's specific force in the bone's "
        "frame ((d2x/dt2 - g) / g, bone_rot global <- bone, row-major), and the turn curve "
        "(|f x f'| / |f| of f low-passed at turn_hz, then low-passed at smooth_hz) of that and of "
        "a sensor's readings a_g (the same force under a mounting rotation, with noise).",
        {
            "p_m": p,
            "bone_rot": R.reshape(len(t), 9),
            "a_g": a,
            "frame_hz": fs,
            "turn_hz": turn_hz,
            "smooth_hz": smooth_hz,
        },
        {
            "bone_force_g": f_bone,
            "bone_turn": turn_curve(f_bone, fs, turn_hz, smooth_hz),
            "sensor_turn": turn_curve(a, fs, turn_hz, smooth_hz),
        },
    )


def warp_ends(rng: np.random.Generator) -> None:
    """mocap.through_ends: linear / smooth through the pairs, their end pieces along a dense
    warp (the dtw warp's eased ends)."""
    kt = [0.2, 1.1, 1.8, 2.6, 3.9]
    ks = [0.0, 1.5, 3.4, 5.1, 8.0]
    # a dense warp over the span that eases in and out (minimum jerk: speed 0 at both ends),
    # a little uneven; it disagrees with the pairs (source 0.8 at the first pair's take time)
    dt = np.linspace(0.2, 3.9, 112)
    u = (dt - 0.2) / 3.7
    u = u + 0.01 * np.sin(7 * u) * u * (1 - u)
    ds = 8.0 * (10 * u**3 - 15 * u**4 + 6 * u**5)
    t = np.concatenate([[0.0, 0.2, 1.1, 3.9, 4.5], np.sort(rng.uniform(0.2, 3.9, size=40))])
    ot, os_ = through_ends(kt, ks, dt, ds)
    write(
        "mocap.through_ends",
        "eased",
        "Four knots and a dense warp easing in and out: the knots from each end to its nearest "
        "pair taken from the dense warp (strictly before the first pair, after the last, on "
        "both clocks), the pairs kept; the linear and smooth warps through the result.",
        {"take_t": kt, "source_t": ks, "dense_t": dt, "dense_s": ds, "t": t},
        {
            "take_t": ot,
            "source_t": os_,
            "linear": linear_warp(ot, os_, t),
            "smooth": smooth_warp(ot, os_, t),
        },
    )
    write(
        "mocap.through_ends",
        "no_pairs",
        "Only the two ends: the knots as they are (the uniform stretch), whatever the dense warp.",
        {"take_t": [0.2, 3.9], "source_t": [0.0, 8.0], "dense_t": dt, "dense_s": ds, "t": t},
        {
            "take_t": [0.2, 3.9],
            "source_t": [0.0, 8.0],
            "linear": linear_warp([0.2, 3.9], [0.0, 8.0], t),
            "smooth": smooth_warp([0.2, 3.9], [0.0, 8.0], t),
        },
    )


def source_clock(rng: np.random.Generator) -> None:
    """retime.source_clock: a clip's points low-passed on its own clock at SOURCE_SMOOTH_HZ of
    real time under the span's pace (retime.points_on_source_clock), what dtw resynthesises
    the clip from once the span is known; its first key a snap away from the next (as the
    pirouette's), and a pace too slow to low-pass anything."""
    from accmocap.retime.retime import SOURCE_SMOOTH_HZ, points_on_source_clock

    fps, F, K = 30.0, 48, 2
    t = np.arange(F) / fps
    pts = np.stack(
        [
            np.column_stack([0.3 * np.sin(2.1 * t), 0.2 * np.cos(1.3 * t + k), 0.9 + 0.05 * t])
            for k in range(K)
        ],
        axis=1,
    )
    pts += 0.002 * rng.normal(size=pts.shape)
    pts[0] += np.array([0.25, -0.3, 0.1])  # a snap: the first key far from the next
    for name, pace in (("snap", 2.5), ("fast", 0.5)):
        out = points_on_source_clock(pts, fps, pace)
        write(
            "retime.source_clock",
            name,
            f"A clip's {K} points at {fps:g} fps (rows of K x 3), its first key a snap from the "
            f"next, low-passed on its own clock at SOURCE_SMOOTH_HZ ({SOURCE_SMOOTH_HZ:g} Hz) of "
            f"real time under pace {pace:g} (source s per take s), each end kept moving; "
            "smoothed false (points as given) where the cutoff reaches 0.45 of the key rate.",
            {"points": pts.reshape(F, 3 * K), "K": K, "fps": fps, "pace": pace},
            {
                "smoothed": out is not None,
                "points": (pts if out is None else out).reshape(F, 3 * K),
            },
        )


def main() -> None:
    rng = np.random.default_rng(1406)
    accel_curves(rng)
    peaks(rng)
    warp(rng)
    pairs(rng)
    dtw(rng)
    dtw_polish(np.random.default_rng(1407))
    dtw_span(np.random.default_rng(1408))
    cubic_spline(np.random.default_rng(1409))
    auto_pairs(np.random.default_rng(1410))
    turn_curves(np.random.default_rng(1410))
    warp_ends(np.random.default_rng(1411))
    source_clock(np.random.default_rng(1411))


if __name__ == "__main__":
    main()
