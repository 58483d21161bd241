"""glTF 2.0 in (binary GLB, or .gltf JSON with its buffers embedded as data: URIs): the first
animation's node channels, resampled at a uniform rate.

- Joints: the first skin's joints if there is a skin, else every animated node and its
  ancestors; a joint's parent is its nearest ancestor among the joints.
- The rest pose is the nodes' own TRS (or matrix); a joint's world rotation from rest is
  W(t) = world(t) · world_rest^-1, taken from Y up (facing +Z) into our global frame.
- Samplers: LINEAR (quaternions slerped), STEP, CUBICSPLINE (its values, not its tangents);
  float outputs only. The rate: the animation's `extras.fps` (ours writes it), else 1 / the
  median key step rounded to a whole number, at most 240.
- Refused with a reason: not glTF 2.0, no animation, buffers in separate files, NaN.
"""

from __future__ import annotations

import base64
import json
import math
import struct

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from accmocap.clips.keys import ClipKeys, check_finite, rest_directions
from accmocap.errors import UserError
from accmocap.export.axes import M_GLOBAL_FROM_YUP

_SIZE = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
_DTYPE = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
MAX_FRAMES = 2_000_000


def _split(data: bytes, name: str) -> tuple[dict, bytes | None]:
    if data[:4] == b"glTF":
        try:
            _, version, _ = struct.unpack_from("<4sII", data, 0)
            length, kind = struct.unpack_from("<I4s", data, 12)
            doc = json.loads(data[20 : 20 + length])
            binary = None
            at = 20 + length
            if at + 8 <= len(data):
                blen, bkind = struct.unpack_from("<I4s", data, at)
                if bkind == b"BIN\0":
                    binary = data[at + 8 : at + 8 + blen]
                    if len(binary) < blen:
                        raise UserError(f"{name} is truncated: its binary chunk is cut short")
        except (struct.error, ValueError, UnicodeDecodeError):
            raise UserError(f"{name}: the GLB container is damaged") from None
        if version != 2 or kind != b"JSON":
            raise UserError(f"{name} is not glTF 2.0 (version {version})")
        return doc, binary
    try:
        doc = json.loads(data)
    except (ValueError, UnicodeDecodeError):
        raise UserError(f"{name} is neither glTF (JSON) nor GLB") from None
    if not isinstance(doc, dict) or str(doc.get("asset", {}).get("version", "")) != "2.0":
        raise UserError(f"{name} is not glTF 2.0")
    return doc, None


def _buffers(doc: dict, binary: bytes | None, name: str) -> list[bytes]:
    out = []
    for k, b in enumerate(doc.get("buffers") or []):
        uri = b.get("uri")
        if uri is None:
            if binary is None:
                raise UserError(f"{name}: buffer {k} has no data")
            out.append(binary)
        elif uri.startswith("data:"):
            out.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            raise UserError(f"{name} keeps its data in {uri!r}: export it as one .glb file")
    return out


def _accessor(doc: dict, buffers: list[bytes], index: int, name: str) -> NDArray[np.float64]:
    try:
        acc = doc["accessors"][index]
        view = doc["bufferViews"][acc["bufferView"]]
        ctype, width = acc["componentType"], _WIDTH[acc["type"]]
        count = acc["count"]
        buf = buffers[view["buffer"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        stride = view.get("byteStride") or _SIZE[ctype] * width
        raw = np.frombuffer(
            buf, dtype=np.uint8, count=stride * (count - 1) + _SIZE[ctype] * width, offset=start
        )
    except (KeyError, IndexError, ValueError, TypeError):
        raise UserError(f"{name}: accessor {index} points outside its data") from None
    rows = np.lib.stride_tricks.as_strided(raw, (count, _SIZE[ctype] * width), (stride, 1))
    values = np.ascontiguousarray(rows).view(_DTYPE[ctype]).reshape(count, width)
    if ctype != 5126:
        raise UserError(f"{name}: animation data must be float (accessor {index} is not)")
    return values.astype(np.float64)


def _local_matrix(node: dict) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R (3, 3), t (3,)) of a node's rest transform (scale ignored: rotations only)."""
    if "matrix" in node:
        m = np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T
        R = m[:3, :3] / np.linalg.norm(m[:3, :3], axis=0)
        return R, m[:3, 3]
    q = node.get("rotation", [0, 0, 0, 1])
    return Rotation.from_quat(q).as_matrix(), np.array(node.get("translation", [0, 0, 0]), float)


def read_gltf(data: bytes, name: str = "the file") -> ClipKeys:
    doc, binary = _split(data, name)
    anims = doc.get("animations") or []
    if not anims:
        raise UserError(f"{name} has no animation: export it with its animation (an action)")
    buffers = _buffers(doc, binary, name)
    nodes = doc.get("nodes") or []
    N = len(nodes)
    parent = [-1] * N
    for i, nd in enumerate(nodes):
        for c in nd.get("children") or []:
            parent[c] = i
    anim = anims[0]
    tracks: dict[tuple[int, str], tuple[NDArray, NDArray, str]] = {}
    t_end = 0.0
    steps = []
    for ch in anim.get("channels") or []:
        target = ch.get("target") or {}
        path, node = target.get("path"), target.get("node")
        if path not in ("rotation", "translation") or node is None:
            continue
        s = anim["samplers"][ch["sampler"]]
        t = _accessor(doc, buffers, s["input"], name)[:, 0]
        v = _accessor(doc, buffers, s["output"], name)
        interp = s.get("interpolation", "LINEAR")
        if interp == "CUBICSPLINE":
            v = v.reshape(t.size, 3, -1)[:, 1]
        check_finite(name, t, v)
        if t.size == 0 or np.any(np.diff(t) <= 0):
            raise UserError(f"{name}: an animation's key times are not increasing")
        tracks[(node, path)] = (t, v, interp)
        t_end = max(t_end, float(t[-1]))
        if t.size > 1:
            steps.append(float(np.median(np.diff(t))))
    if not tracks:
        raise UserError(f"{name} has no node animation (rotation or translation): nothing to play")
    fps = (anim.get("extras") or {}).get("fps")
    if not (isinstance(fps, (int, float)) and 1 <= fps <= 1000):
        fps = min(240.0, float(round(1.0 / min(steps)))) if steps else 30.0
    # key times are float32: 481 / 60 reads back as 8.0166664, a hair short of frame 481
    last = t_end * fps
    n = (round(last) if abs(last - round(last)) < 1e-3 else math.floor(last)) + 1
    if n > MAX_FRAMES:
        raise UserError(f"{name}: {n} frames at {fps:g} fps; a clip has at most {MAX_FRAMES}")
    times = np.arange(n) / fps
    skins = doc.get("skins") or []
    if skins:
        joints = list(skins[0]["joints"])
    else:
        keep = set()
        for node, _ in tracks:
            while node >= 0 and node not in keep:
                keep.add(node)
                node = parent[node]
        joints = sorted(keep)
    # order joints parents-first
    depth = {}
    for j in joints:
        d, p = 0, parent[j]
        while p >= 0:
            d, p = d + 1, parent[p]
        depth[j] = d
    pos = {j: k for k, j in enumerate(joints)}
    if any(_joint_parent(parent, set(joints), j) not in (-1, *joints[: pos[j]]) for j in joints):
        joints.sort(key=lambda j: depth[j])  # parents first (a skin may list them in any order)
    # world transforms of every node at rest and per frame (nodes in topological order)
    order = sorted(range(N), key=lambda i: _depth(parent, i))
    rest_R = np.empty((N, 3, 3))
    rest_t = np.empty((N, 3))
    W_R = np.empty((n, N, 3, 3))
    W_t = np.empty((n, N, 3))
    for i in order:
        R0, t0 = _local_matrix(nodes[i])
        Rt = np.broadcast_to(R0, (n, 3, 3))
        tt = np.broadcast_to(t0, (n, 3))
        if (i, "rotation") in tracks:
            kt, kv, interp = tracks[(i, "rotation")]
            Rt = _sample_rotation(kt, kv, interp, times)
        if (i, "translation") in tracks:
            kt, kv, interp = tracks[(i, "translation")]
            tt = np.stack([_sample(kt, kv[:, c], interp, times) for c in range(3)], axis=1)
        p = parent[i]
        if p < 0:
            rest_R[i], rest_t[i] = R0, t0
            W_R[:, i], W_t[:, i] = Rt, tt
        else:
            rest_R[i] = rest_R[p] @ R0
            rest_t[i] = rest_t[p] + rest_R[p] @ t0
            W_R[:, i] = W_R[:, p] @ Rt
            W_t[:, i] = W_t[:, p] + np.einsum("fij,fj->fi", W_R[:, p], tt)
    G = M_GLOBAL_FROM_YUP
    jset = set(joints)
    jparents = []
    for j in joints:
        p = parent[j]
        while p >= 0 and p not in jset:
            p = parent[p]
        jparents.append(joints.index(p) if p >= 0 else -1)
    W = W_R[:, joints] @ np.swapaxes(rest_R[joints], -1, -2)
    Wg = G @ W @ G.T
    heads = rest_t[joints] @ G.T
    names = [nodes[j].get("name") or f"node{j}" for j in joints]
    quat = Rotation.from_matrix(Wg.reshape(-1, 3, 3)).as_quat().reshape(n, len(joints), 4)
    return ClipKeys(
        joints=names,
        parents=jparents,
        fps=float(fps),
        rest_head_m=heads,
        rest_dir_m=rest_directions(jparents, heads, {}, names),
        quat_xyzw=quat.astype(np.float32),
        root_m=(W_t[:, joints[0]] @ G.T).astype(np.float32),
    )


def _joint_parent(parent: list[int], joints: set[int], j: int) -> int:
    p = parent[j]
    while p >= 0 and p not in joints:
        p = parent[p]
    return p


def _depth(parent: list[int], i: int) -> int:
    d = 0
    while parent[i] >= 0:
        i, d = parent[i], d + 1
    return d


def _sample(kt: NDArray, kv: NDArray, interp: str, times: NDArray) -> NDArray:
    if interp == "STEP":
        idx = np.clip(np.searchsorted(kt, times, side="right") - 1, 0, kt.size - 1)
        return kv[idx]
    return np.interp(times, kt, kv)


def _sample_rotation(kt: NDArray, kv: NDArray, interp: str, times: NDArray) -> NDArray[np.float64]:
    q = kv / np.linalg.norm(kv, axis=1, keepdims=True)
    if kt.size == 1 or interp == "STEP":
        idx = np.clip(np.searchsorted(kt, times, side="right") - 1, 0, kt.size - 1)
        return Rotation.from_quat(q[idx]).as_matrix()
    return Slerp(kt, Rotation.from_quat(q))(np.clip(times, kt[0], kt[-1])).as_matrix()
