"""glTF 2.0 binary (GLB) out: the humanoid as nodes, skinned, with one animation.

- Nodes: one per humanoid bone, with its rest translation (metres, Y up, facing +Z:
  accmocap.export.axes) and no rest rotation (a T-pose; the BVH's rest); the root's node
  carries where the root is.
- A skin lists every bone node as a joint, so importers (Blender's among them) build an
  armature, not empties; a mesh skinned to it (one box per bone, the viewport's puppet) makes
  the skin used, as the glTF validator wants it.
- One animation: per joint a rotation channel, and the root's translation, LINEAR samplers on
  one time accessor (seconds from 0, with min and max); unit quaternions kept in one
  hemisphere from key to key (q and -q are one rotation; interpolating across the sign would
  spin the long way round). The frame rate is in the animation's and the asset's `extras`
  (`{"fps": 60.0}`).
- glTF's unit is the metre: `units` does not apply.
"""

from __future__ import annotations

import json
import struct
from typing import IO

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from accmocap import __version__
from accmocap.export.axes import M_YUP_FROM_GLOBAL
from accmocap.export.bvh import local_rotations_yup
from accmocap.export.pose import ExportFrames, PoseSource, iter_poses
from accmocap.export.skeleton import Skeleton, humanoid_skeleton

FLOAT, UBYTE, USHORT = 5126, 5121, 5123
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
BOX_THICKNESS_M = 0.04

# a unit box from (0, -1/2, -1/2) to (1, 1/2, 1/2) in the limb frame (x along the bone)
_BOX = np.array(
    [[x, y, z] for x in (0.0, 1.0) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], dtype=np.float64
)
_BOX_TRIANGLES = np.array(
    [
        [0, 1, 3],
        [0, 3, 2],
        [4, 6, 7],
        [4, 7, 5],  # x = 0, x = 1
        [0, 4, 5],
        [0, 5, 1],
        [2, 3, 7],
        [2, 7, 6],  # y = -1/2, y = 1/2
        [0, 2, 6],
        [0, 6, 4],
        [1, 5, 7],
        [1, 7, 3],  # z = -1/2, z = 1/2
    ],
    dtype=np.uint16,
)


def puppet_mesh(
    skel: Skeleton,
) -> tuple[NDArray[np.float32], NDArray[np.uint8], NDArray[np.uint16]]:
    """Positions (V, 3) at rest (Y up), the joint of each vertex (V,), triangle indices."""
    heads = skel.rest_heads()
    pos, joint, tri = [], [], []
    for b in range(len(skel.names)):
        size = np.array([skel.length_m[b], BOX_THICKNESS_M, BOX_THICKNESS_M])
        local = _BOX * size
        world = heads[b] + local @ skel.R_rest[b].T
        tri.append(_BOX_TRIANGLES + 8 * b)
        pos.append(world @ M_YUP_FROM_GLOBAL.T)
        joint.append(np.full(8, b))
    return (
        np.concatenate(pos).astype(np.float32),
        np.concatenate(joint).astype(np.uint8),
        np.concatenate(tri).astype(np.uint16),
    )


def hemisphere_continuous(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternions (n, ..., 4) with signs flipped so that each is within 90 degrees (in 4D) of
    the one before."""
    if q.shape[0] < 2:
        return q
    dots = np.sum(q[1:] * q[:-1], axis=-1)
    flips = np.concatenate([np.zeros((1,) + dots.shape[1:], bool), dots < 0])
    sign = np.where(np.cumsum(flips, axis=0) % 2 == 1, -1.0, 1.0)
    return q * sign[..., None]


class _Bin:
    """The binary chunk: buffer views appended, each 4-byte aligned."""

    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.size = 0
        self.views: list[dict] = []

    def add(self, data: bytes, target: int | None = None) -> int:
        view = {"buffer": 0, "byteOffset": self.size, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.views.append(view)
        pad = (-len(data)) % 4
        self.parts.append(data + b"\0" * pad)
        self.size += len(data) + pad
        return len(self.views) - 1


def write_glb(
    out: IO[bytes], source: PoseSource, frames: ExportFrames, skel: Skeleton | None = None
) -> int:
    """Writes the GLB; returns the number of frames (keys per channel)."""
    skel = skel or humanoid_skeleton(source.rig)
    B, n = len(skel.names), frames.count
    quats = np.empty((n, B, 4), dtype=np.float32)
    root = np.empty((n, 3), dtype=np.float32)
    prev: NDArray[np.float64] | None = None
    for chunk in iter_poses(source, frames, skel=skel):
        c = chunk.times_s.size
        q = Rotation.from_matrix(local_rotations_yup(skel, chunk.R).reshape(-1, 3, 3)).as_quat()
        q = q.reshape(c, B, 4)
        if prev is not None:
            q = hemisphere_continuous(np.concatenate([prev[None], q]))[1:]
        else:
            q = hemisphere_continuous(q)
        prev = q[-1]
        quats[chunk.first : chunk.first + c] = q
        root[chunk.first : chunk.first + c] = chunk.heads_m[:, 0] @ M_YUP_FROM_GLOBAL.T

    binary = _Bin()
    accessors: list[dict] = []

    def accessor(
        data: NDArray, kind: str, ctype: int, target: int | None = None, minmax: bool = False
    ) -> int:
        view = binary.add(np.ascontiguousarray(data).tobytes(), target)
        acc = {
            "bufferView": view,
            "componentType": ctype,
            "count": int(data.shape[0]),
            "type": kind,
        }
        if minmax:
            flat = data.reshape(data.shape[0], -1)
            acc["min"] = [float(v) for v in flat.min(axis=0)]
            acc["max"] = [float(v) for v in flat.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    offsets = skel.rest_offsets_global() @ M_YUP_FROM_GLOBAL.T
    children: list[list[int]] = [[] for _ in range(B)]
    for i, p in enumerate(skel.parents):
        if p >= 0:
            children[p].append(i)
    nodes: list[dict] = []
    for i, name in enumerate(skel.names):
        node: dict = {"name": name, "translation": [float(v) for v in offsets[i]]}
        if children[i]:
            node["children"] = children[i]
        nodes.append(node)

    positions, joints, triangles = puppet_mesh(skel)
    weights = np.zeros((positions.shape[0], 4), dtype=np.float32)
    weights[:, 0] = 1.0
    joints4 = np.zeros((positions.shape[0], 4), dtype=np.uint8)
    joints4[:, 0] = joints
    a_pos = accessor(positions, "VEC3", FLOAT, ARRAY_BUFFER, minmax=True)
    a_joints = accessor(joints4, "VEC4", UBYTE, ARRAY_BUFFER)
    a_weights = accessor(weights, "VEC4", FLOAT, ARRAY_BUFFER)
    a_index = accessor(triangles.reshape(-1), "SCALAR", USHORT, ELEMENT_ARRAY_BUFFER)
    heads_yup = skel.rest_heads() @ M_YUP_FROM_GLOBAL.T
    ibm = np.tile(np.eye(4, dtype=np.float32), (B, 1, 1))
    ibm[:, 3, :3] = -heads_yup  # column-major: the translation is the 4th column
    a_ibm = accessor(ibm.reshape(B, 16), "MAT4", FLOAT)

    times = (np.arange(n, dtype=np.float64) / frames.fps).astype(np.float32)
    a_time = accessor(times, "SCALAR", FLOAT, minmax=True)
    samplers, channels = [], []
    for i in range(B):
        a_q = accessor(np.ascontiguousarray(quats[:, i]), "VEC4", FLOAT)
        samplers.append({"input": a_time, "output": a_q, "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": i, "path": "rotation"}})
    a_root = accessor(root, "VEC3", FLOAT)
    samplers.append({"input": a_time, "output": a_root, "interpolation": "LINEAR"})
    channels.append({"sampler": len(samplers) - 1, "target": {"node": 0, "path": "translation"}})

    mesh_node = len(nodes)
    nodes.append({"name": "Body", "mesh": 0, "skin": 0})
    extras = {"fps": float(frames.fps)}
    doc = {
        "asset": {"version": "2.0", "generator": f"accmocap {__version__}", "extras": extras},
        "scene": 0,
        "scenes": [{"name": "accmocap", "nodes": [0, mesh_node]}],
        "nodes": nodes,
        "meshes": [
            {
                "name": "Body",
                "primitives": [
                    {
                        "attributes": {
                            "POSITION": a_pos,
                            "JOINTS_0": a_joints,
                            "WEIGHTS_0": a_weights,
                        },
                        "indices": a_index,
                        "mode": 4,
                    }
                ],
            }
        ],
        "skins": [
            {
                "name": "Armature",
                "joints": list(range(B)),
                "inverseBindMatrices": a_ibm,
                "skeleton": 0,
            }
        ],
        "animations": [
            {"name": "take", "samplers": samplers, "channels": channels, "extras": extras}
        ],
        "accessors": accessors,
        "bufferViews": binary.views,
        "buffers": [{"byteLength": binary.size}],
    }
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()
    text += b" " * ((-len(text)) % 4)
    total = 12 + 8 + len(text) + 8 + binary.size
    out.write(struct.pack("<4sII", b"glTF", 2, total))
    out.write(struct.pack("<I4s", len(text), b"JSON"))
    out.write(text)
    out.write(struct.pack("<I4s", binary.size, b"BIN\0"))
    for part in binary.parts:
        out.write(part)
    return n
