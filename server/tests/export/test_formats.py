"""What an importer reads besides the poses: BVH structure and Euler continuity, the GLB's
quaternion hemisphere and frame rate, the CSV's columns, and the pose pipeline against the
solver itself."""

from __future__ import annotations

import io
import json
import struct

import numpy as np
import pytest
from accmocap.export.bvh import EulerUnwrapper, write_bvh
from accmocap.export.csv import write_csv
from accmocap.export.gltf import write_glb
from accmocap.export.pose import export_frames, iter_poses
from accmocap.export.skeleton import HUMANOID_NAMES, humanoid_name, humanoid_skeleton
from accmocap.mocap.smoothing import frame_rate_hz, lowpass_zero_phase
from accmocap.mocap.solve import SolveBone, solve_frames
from accmocap.mocap.twist import twist_at


def test_the_pose_pipeline_is_the_solver_with_the_pages_smoothing_and_twist(take):
    doc, t, v, source = take
    frames = export_frames(source, fps=50)
    times = frames.times(0, frames.count)
    R = np.concatenate([c.R for c in iter_poses(source, frames)])
    # the reference: the session page's steps, written out again here
    vs = lowpass_zero_phase(v, 6.0, frame_rate_hz(t))
    vi = np.stack([np.interp(times, t, vs[:, c]) for c in range(15)], axis=1)
    names = [b["name"] for b in doc["rig"]["bones"]]
    bones = [
        SolveBone(
            ["s1", "s2", "s3", "s4", "s5"].index(doc["sensor_assignment"][n]["position"]),
            np.asarray(doc["mounting_calibrations"][n]["R_limb_from_sensor"]),
        )
        for n in names
    ]
    twist = np.zeros((times.size, len(names)))
    for b, n in enumerate(names):
        keys = sorted((k["t_s"], k["twist_rad"]) for k in doc["twist_keys"] if k["bone"] == n)
        if keys:
            twist[:, b] = twist_at([k[0] for k in keys], [k[1] for k in keys], times)
    ref, _ = solve_frames(vi, bones, twist)
    for b, n in enumerate(names):  # torso -> Spine, right_upper_arm -> RightArm, ...
        h = HUMANOID_NAMES.index(humanoid_name(n))
        np.testing.assert_allclose(R[:, h], ref[:, b], atol=1e-9)
    # bones without a sensor keep their rest pose relative to their parent
    skel = humanoid_skeleton(doc["rig"])
    chest, spine = HUMANOID_NAMES.index("Chest"), HUMANOID_NAMES.index("Spine")
    np.testing.assert_allclose(
        R[:, chest], R[:, spine] @ skel.R_rest[spine].T @ skel.R_rest[chest], atol=1e-12
    )
    np.testing.assert_allclose(R[:, 0], np.broadcast_to(skel.R_rest[0], R[:, 0].shape))


def test_the_humanoid_takes_the_rigs_lengths_and_places(take):
    doc, *_ = take
    from accmocap.mocap.chain import chain_positions

    skel = humanoid_skeleton(doc["rig"])
    heads = skel.rest_heads()
    rig = doc["rig"]["bones"]
    rig_names = [b["name"] for b in rig]
    order = [humanoid_name(n) for n in rig_names]
    assert len(order) >= 5
    start, _ = chain_positions(
        np.stack([skel.R_rest[HUMANOID_NAMES.index(h)] for h in order]),
        [rig_names.index(b["parent"]) if b.get("parent") else -1 for b in rig],
        [b["length_m"] for b in rig],
        [b["offset_m"] for b in rig],
        doc["rig"]["root_m"],
    )
    for k, n in enumerate(order):
        np.testing.assert_allclose(heads[HUMANOID_NAMES.index(n)], start[k], atol=1e-12)


def test_bvh_structure(take):
    _, _, _, source = take
    out = io.StringIO()
    write_bvh(out, source, export_frames(source, 24))
    text = out.getvalue()
    head, motion = text.split("MOTION\n")
    assert head.count("ROOT ") == 1 and "CHANNELS 6 Xposition Yposition Zposition" in head
    assert head.count("CHANNELS 3 Zrotation Xrotation Yrotation") == 18
    ends = head.split("End Site")[1:]
    assert len(ends) == 5  # head, hands, feet
    for e in ends:
        off = np.array(e.split("OFFSET")[1].split("\n")[0].split(), float)
        assert np.linalg.norm(off) > 0.05
    lines = motion.splitlines()
    n = int(lines[0].split()[1])
    assert lines[1] == "Frame Time: 0.041666666667"
    rows = np.loadtxt(lines[2:])
    assert rows.shape == (n, 6 + 3 * 18) and "," not in motion


def test_euler_angles_are_unwrapped_through_a_full_spin_and_gimbal():
    from scipy.spatial.transform import Rotation

    # a joint spinning 3 turns about Y while tipping through 90 degrees about X
    s = np.linspace(0, 1, 2000)
    R = (
        Rotation.from_euler("Y", 6 * np.pi * s[:, None])
        * Rotation.from_euler("X", np.pi * s[:, None])
    ).as_matrix()
    unwrap = EulerUnwrapper(1)
    e = np.concatenate([unwrap(R[k : k + 300, None]) for k in range(0, 2000, 300)])[:, 0]
    assert np.abs(np.diff(e, axis=0)).max() < 5  # degrees per frame: no 360 or 180 jumps
    back = Rotation.from_euler("ZXY", e, degrees=True).as_matrix()
    np.testing.assert_allclose(back, R, atol=1e-9)


def _glb_json(data: bytes) -> dict:
    length = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20 : 20 + length])


def test_glb_keys_one_hemisphere_fps_in_extras_and_skin(take, tmp_path):
    _, _, _, source = take
    out = io.BytesIO()
    n = write_glb(out, source, export_frames(source, 60))
    data = out.getvalue()
    doc = _glb_json(data)
    assert doc["animations"][0]["extras"]["fps"] == 60.0
    assert doc["skins"][0]["joints"] == list(range(19))
    assert {s["interpolation"] for s in doc["animations"][0]["samplers"]} == {"LINEAR"}
    t_acc = doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]
    assert t_acc["count"] == n and t_acc["min"] == [0.0]
    assert t_acc["max"][0] == pytest.approx((n - 1) / 60, abs=1e-6)
    from accmocap.clips.gltf_reader import _accessor, _split

    d, binary = _split(data, "x")
    for s in doc["animations"][0]["samplers"][:19]:
        q = _accessor(d, [binary], s["output"], "x")
        assert np.allclose(np.linalg.norm(q, axis=1), 1, atol=1e-6)
        assert np.all(np.sum(q[1:] * q[:-1], axis=1) > 0)  # never across the sign


def test_csv_columns_and_unit_quaternions(take):
    _, _, _, source = take
    out = io.StringIO()
    write_csv(out, source, export_frames(source, 60, 0, 1))
    header, *rows = out.getvalue().splitlines()
    cols = header.split(",")
    assert cols[:8] == [
        "t",
        "Hips.px",
        "Hips.py",
        "Hips.pz",
        "Hips.qw",
        "Hips.qx",
        "Hips.qy",
        "Hips.qz",
    ]
    assert len(cols) == 1 + 7 * 19 and len(rows) == 61
    data = np.loadtxt(rows, delimiter=",")
    assert data[0, 0] == 0 and data[-1, 0] == pytest.approx(1.0)
    q = data[:, 1:].reshape(61, 19, 7)[..., 3:]
    assert np.allclose(np.linalg.norm(q, axis=-1), 1, atol=1e-5)
    assert data[0, 3] == pytest.approx(0.9)  # the hips' head, z up, metres


def test_the_fast_bvh_path_writes_the_general_paths_numbers(take):
    from accmocap.export.bvh import write_bvh_general

    _, _, _, source = take
    frames = export_frames(source, 60)
    fast, general = io.StringIO(), io.StringIO()
    write_bvh(fast, source, frames, "cm")
    write_bvh_general(general, source, frames, "cm")
    a_head, a_motion = fast.getvalue().split("MOTION\n")
    b_head, b_motion = general.getvalue().split("MOTION\n")
    assert a_head == b_head
    A = np.loadtxt(a_motion.splitlines()[2:])
    B = np.loadtxt(b_motion.splitlines()[2:])
    np.testing.assert_allclose(A, B, atol=2e-4)  # the last digit written
