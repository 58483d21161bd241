"""The clip readers on files not made by us: any BVH channel order, Z up, centimetres; glTF with
STEP and CUBICSPLINE samplers and no skin; and our own GLB read back to the same poses."""

from __future__ import annotations

import base64
import io
import json

import numpy as np
import pytest
from accmocap.clips import read_clip
from accmocap.clips.mapping import default_bone_map, rig_rotations
from accmocap.errors import UserError
from accmocap.export.gltf import write_glb
from accmocap.export.pose import export_frames
from accmocap.export.skeleton import HUMANOID_NAMES
from scipy.spatial.transform import Rotation


def _bvh(order: str, angles: list[float], up: str = "y") -> str:
    # a 170-unit (centimetre) figure: hips, a spine up to a head, and a right arm
    upv = "0 1 0" if up == "y" else "0 0 1"
    up_off = lambda k: " ".join(str(k * float(x)) for x in upv.split())
    arm = "-30 0 0"  # the actor's right is -X in both conventions
    ch = " ".join(f"{a}rotation" for a in order)
    return f"""HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {ch}
  JOINT Spine
  {{
    OFFSET {up_off(10)}
    CHANNELS 3 {ch}
    JOINT Head
    {{
      OFFSET {up_off(50)}
      CHANNELS 3 {ch}
      End Site
      {{
        OFFSET {up_off(110)}
      }}
    }}
  }}
  JOINT RightArm
  {{
    OFFSET {up_off(60)}
    CHANNELS 3 {ch}
    End Site
    {{
      OFFSET {arm}
    }}
  }}
}}
MOTION
Frames: 2
Frame Time: 0.04
0 90 0 0 0 0 0 0 0 0 0 0 0 0 0
0 90 0 {" ".join(str(a) for a in angles)} 0 0 0 0 0 0 0 0 0
"""


@pytest.mark.parametrize("order", ["ZXY", "XYZ", "YZX"])
def test_bvh_any_channel_order_means_the_order_listed(order):
    angles = [30.0, -50.0, 70.0]
    _, keys = read_clip(_bvh(order, angles).encode(), "a.bvh")
    assert (
        keys.fps == 25.0
        and keys.frames == 2
        and keys.joints == ["Hips", "Spine", "Head", "RightArm"]
    )
    # the root's rotation in the file's frame, R = R_first R_second R_third
    want = Rotation.from_euler(order, angles, degrees=True).as_matrix()
    G = np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]])  # Y up facing +Z -> ours
    got = Rotation.from_quat(keys.quat_xyzw[1, 0]).as_matrix()
    np.testing.assert_allclose(got, G @ want @ G.T, atol=1e-6)
    # centimetres found from the height (1.7 units would be metres), heads in metres
    assert keys.rest_head_m[2, 2] == pytest.approx(0.6)


def test_bvh_z_up_is_found_from_the_head():
    _, y = read_clip(_bvh("ZXY", [0, 0, 0], "y").encode(), "y.bvh")
    _, z = read_clip(_bvh("ZXY", [0, 0, 0], "z").encode(), "z.bvh")
    # both stand up along our z: the head above the hips
    for keys in (y, z):
        assert keys.rest_dir_m[1] @ [0, 0, 1] > 0.09
        assert keys.rest_head_m[2, 2] == pytest.approx(0.6)


def _gltf(interp: str) -> bytes:
    # two nodes, no skin: "root" with child "arm"; the arm turns 90 degrees about Y over 1 s
    q0 = [0.0, 0.0, 0.0, 1.0]
    q1 = list(Rotation.from_euler("y", 90, degrees=True).as_quat())
    t = np.array([0.0, 1.0], np.float32)
    if interp == "CUBICSPLINE":
        out = np.array([[0, 0, 0, 0], q0, [0, 0, 0, 0], [0, 0, 0, 0], q1, [0, 0, 0, 0]], np.float32)
    else:
        out = np.array([q0, q1], np.float32)
    blob = t.tobytes() + out.tobytes()
    doc = {
        "asset": {"version": "2.0"},
        "nodes": [
            {"name": "root", "children": [1]},
            {"name": "arm", "translation": [0, 1, 0], "children": [2]},
            {"name": "hand", "translation": [-0.3, 0, 0]},
        ],
        "buffers": [
            {
                "byteLength": len(blob),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode(),
            }
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 8},
            {"buffer": 0, "byteOffset": 8, "byteLength": len(blob) - 8},
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 2,
                "type": "SCALAR",
                "min": [0],
                "max": [1],
            },
            {"bufferView": 1, "componentType": 5126, "count": len(out), "type": "VEC4"},
        ],
        "animations": [
            {
                "extras": {"fps": 10},
                "samplers": [{"input": 0, "output": 1, "interpolation": interp}],
                "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}],
            }
        ],
    }
    return json.dumps(doc).encode()


# CUBICSPLINE is read as its values (tangents ignored), slerped like LINEAR
@pytest.mark.parametrize(
    "interp, mid_deg", [("LINEAR", 45.0), ("STEP", 0.0), ("CUBICSPLINE", 45.0)]
)
def test_gltf_samplers(interp, mid_deg):
    fmt, keys = read_clip(_gltf(interp), "a.gltf")
    assert fmt == "gltf" and keys.joints == ["root", "arm"]  # animated nodes and ancestors
    assert keys.fps == 10.0 and keys.frames == 11  # the rate from extras.fps
    angle = np.degrees(Rotation.from_quat(keys.quat_xyzw[:, 1]).magnitude())
    assert angle[5] == pytest.approx(mid_deg, abs=1e-4)
    assert angle[-1] == pytest.approx(90.0, abs=1e-4)


def test_gltf_extras_fps_and_refusals():
    bad = json.loads(_gltf("LINEAR"))
    bad["animations"] = []
    with pytest.raises(UserError, match="no animation"):
        read_clip(json.dumps(bad).encode(), "x.gltf")
    bad = json.loads(_gltf("LINEAR"))
    bad["buffers"][0]["uri"] = "take.bin"
    with pytest.raises(UserError, match="export it as one .glb"):
        read_clip(json.dumps(bad).encode(), "x.gltf")
    bad = json.loads(_gltf("LINEAR"))
    bad["accessors"] = "nonsense"
    with pytest.raises(UserError, match="damaged|outside"):
        read_clip(json.dumps(bad).encode(), "x.gltf")


def test_our_glb_read_back_plays_the_same_poses(take):
    doc, _, _, source = take
    frames = export_frames(source, 60)
    out = io.BytesIO()
    write_glb(out, source, frames)
    fmt, keys = read_clip(out.getvalue(), "take.glb")
    assert fmt == "gltf" and keys.joints == HUMANOID_NAMES and keys.fps == 60.0
    assert keys.frames == frames.count
    bones = [b["name"] for b in doc["rig"]["bones"]]
    bone_map = default_bone_map(keys.joints, bones)
    assert set(bone_map.values()) == set(bones)
    R, driven = rig_rotations(keys, bone_map, bones, np.arange(frames.count) / 60)
    want = source.rig_pose(frames.times(0, frames.count))
    cos = (np.trace(np.swapaxes(R, -1, -2) @ want, axis1=-2, axis2=-1) - 1) / 2
    assert driven.all() and np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 0.01
