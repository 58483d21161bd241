"""Our BVH and GLB imported into real Blender (the `bpy` wheel): every bone of every frame points
where our solve points it (within 0.5 degrees), the frame count and rate are exact, the armature
has the humanoid names; the GLB passes the Khronos validator."""

from __future__ import annotations

import numpy as np
import pytest
from accmocap.export import write_export
from accmocap.export.axes import M_YUP_FROM_GLOBAL
from accmocap.export.pose import export_frames, iter_poses
from accmocap.export.skeleton import HUMANOID_NAMES, humanoid_skeleton
from conftest import blender_pose, validate_gltf

# Blender's importers turn Y-up (X, Y, Z) into Blender's (X, -Z, Y)
B_FROM_YUP = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
B_FROM_GLOBAL = B_FROM_YUP @ M_YUP_FROM_GLOBAL


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1, 1)))


@pytest.mark.parametrize("fmt", ["bvh", "glb"])
def test_blender_imports_our_export_with_the_same_poses(take, tmp_path, fmt):
    doc, _, _, source = take
    frames = export_frames(source, fps=60)
    path = tmp_path / f"take.{fmt}"
    write_export(path, fmt, source, frames)
    if fmt == "glb":
        report = validate_gltf(path)
        assert (report["numErrors"], report["numWarnings"]) == (0, 0), report["messages"]
    got = blender_pose(path, tmp_path)

    assert list(got["names"]) == HUMANOID_NAMES
    assert int(got["keys"]) == frames.count == int(source.duration_s * 60) + 1 > 400
    assert float(got["fps"]) == pytest.approx(60.0, abs=1e-6)
    np.testing.assert_allclose(
        got["key_frames"] - got["key_frames"][0], np.arange(frames.count), atol=1e-3
    )

    skel = humanoid_skeleton(doc["rig"])
    R = np.concatenate([c.R for c in iter_poses(source, frames)])
    heads = np.concatenate([c.heads_m for c in iter_poses(source, frames)])
    rest = got["rest"][:, :3, :3]
    posed = got["posed"][:, :, :3, :3]
    delta = posed @ np.linalg.inv(rest)[None]  # Blender's rotation of each bone from its rest
    rest_dir = skel.R_rest[:, :, 0] @ B_FROM_GLOBAL.T
    blender_dir = np.einsum("fbij,bj->fbi", delta, rest_dir)
    ours = R[..., 0] @ B_FROM_GLOBAL.T
    err = _angle_deg(blender_dir, ours)
    assert err.max() < 0.5, f"worst bone {HUMANOID_NAMES[np.argmax(err.max(axis=0))]}"
    # and the whole rotation (the twist about the bone too), and every joint's place
    ours_delta = B_FROM_GLOBAL @ (R @ np.swapaxes(skel.R_rest, -1, -2)) @ B_FROM_GLOBAL.T
    cos = (np.trace(np.swapaxes(ours_delta, -1, -2) @ delta, axis1=-2, axis2=-1) - 1) / 2
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 0.5
    np.testing.assert_allclose(got["heads"], heads @ B_FROM_GLOBAL.T, atol=1e-3)
    # the sensors really moved the bones (a test of a still rig would prove nothing)
    arm = HUMANOID_NAMES.index("RightForeArm")
    assert _angle_deg(ours[:, arm], ours[:1, arm]).max() > 60
