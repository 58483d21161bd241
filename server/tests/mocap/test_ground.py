"""Ground contact (issue 12, item 6): a walk for the legs template, calibrated from the
template's own calibration take, walks on the ground instead of floating."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from accmocap.mocap import SolveBone, chain_positions, mounting_calibration, solve_frames
from accmocap.mocap.ground import ground_contact_on, ground_lift_m, grounded, has_legs
from accmocap.mocap.solve import solve_root_m
from accmocap.sim.templates import TEMPLATES, TemplateCalibrationMotion, make_template_motion

WALK = Path(__file__).resolve().parents[3] / "fixtures" / "motions" / "cmu-07_01-walk.bvh"
LEGS = TEMPLATES["legs"]


def _held(motion, pose: str) -> np.ndarray:
    seg = next(s for s in motion.segments if s.get("pose") == pose)
    return motion.specific_force_g(np.linspace(seg["t0_s"] + 0.3, seg["t1_s"] - 0.3, 30))


def _walk_solved():
    seed = 7
    cal = TemplateCalibrationMotion("legs", 20.0, seed)
    h, v = _held(cal, "H"), _held(cal, "V")
    bones = [
        SolveBone(
            k, mounting_calibration(h[:, k], v[:, k], (0, 0, -1), b.expect_b).R_limb_from_sensor
        )
        for k, b in enumerate(LEGS.bones)
    ]
    walk = make_template_motion("bvh:" + str(WALK), "legs", 12.0, seed, {"speed": 0.25})
    t = np.arange(1.5, 11.0, 1 / 30)
    R, _ = solve_frames(walk.specific_force_g(t).reshape(len(t), 15), bones)
    names = [b.name for b in LEGS.bones]
    parents = [names.index(b.parent) if b.parent else -1 for b in LEGS.bones]
    shape = (parents, [b.length_m for b in LEGS.bones], [b.offset_m for b in LEGS.bones])
    return R, shape


def test_a_walk_walks_on_the_ground() -> None:
    R, (parents, lengths, offsets) = _walk_solved()
    floating = solve_root_m(R, parents, lengths, offsets, LEGS.root_m, ground_contact=False)
    start, end = chain_positions(R, parents, lengths, offsets, LEGS.root_m)
    lowest = np.minimum(start[..., 2].min(-1), end[..., 2].min(-1))
    assert np.all(floating[:, 2] == 1.0)
    assert 0.08 < np.median(lowest) < 0.2  # the "feet about 12 cm above the ground"
    root = solve_root_m(R, parents, lengths, offsets, LEGS.root_m, ground_contact=True)
    lowest_now = lowest + (root[:, 2] - LEGS.root_m[2])  # every joint moves with the root
    assert np.abs(lowest_now).max() < 1e-12  # a foot on the ground in every frame
    # the hips bob as the knees bend, below the straight-legged height (0.88 m)
    assert 0.75 < root[:, 2].min() and root[:, 2].max() < 0.89
    assert root[:, 2].max() - root[:, 2].min() > 0.005


def test_grounded_lifts_the_whole_body_by_one_amount() -> None:
    start = np.array([[[0, 0, 0.5], [0, 0, 0.2]]])
    end = np.array([[[0, 0, 0.2], [0, 0, -0.1]]])
    assert ground_lift_m(start, end).tolist() == [0.1]
    s, e = grounded(start, end)
    assert e[0, 1, 2] == 0.0 and s[0, 0, 2] == 0.6


def test_the_assumption_is_switchable_and_on_where_the_rig_has_legs() -> None:
    legs = [b.name for b in LEGS.bones]
    arms = [b.name for b in TEMPLATES["upper_body"].bones]
    assert has_legs(legs) and not has_legs(arms)
    assert ground_contact_on(None, legs) and not ground_contact_on(None, arms)
    assert not ground_contact_on(False, legs) and ground_contact_on(True, arms)
