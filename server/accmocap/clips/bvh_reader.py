"""BVH in: any channel order, any units, Y or Z up, one skeleton.

- Rotation channels apply in the order listed (R = R_first · R_second · R_third, intrinsic), the
  reading of every BVH tool; positions add to the joint's OFFSET for a non-root joint; the
  root's position channels give its place (its OFFSET is added, as three.js does; most files
  have a zero root OFFSET, where every reader agrees).
- Up axis: `up="auto"` takes the axis the head (a joint named head, else neck) is furthest
  along from the root at rest, else Y; a Y-up file faces +Z, a Z-up one -Y (Blender's front).
- Units: the rest pose's height decides: 1 to 3 units tall is metres, 100 to 250 centimetres,
  anything else (CMU's files, inches) is scaled to stand 1.70 m tall.
- Refused with a reason: not a BVH, several ROOTs, a truncated MOTION, a row whose number count
  does not match the channels, NaN, a frame time that is not positive.
"""

from __future__ import annotations

import math
import re

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from accmocap.clips.keys import ClipKeys, check_finite, rest_directions
from accmocap.errors import UserError

# (x, y, z)_global from a file's axes: Y up facing +Z, or Z up facing -Y
GLOBAL_FROM_Y_UP = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
GLOBAL_FROM_Z_UP = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
_CHANNELS = {"xposition", "yposition", "zposition", "xrotation", "yrotation", "zrotation"}
MAX_FRAMES = 2_000_000


def _axes(up: str, heads: NDArray[np.float64], names: list[str]) -> NDArray[np.float64]:
    if up == "y":
        return GLOBAL_FROM_Y_UP
    if up == "z":
        return GLOBAL_FROM_Z_UP
    if up != "auto":
        raise UserError(f"up must be auto, y or z, not {up!r}")
    for key in ("head", "neck"):
        hit = [j for j, n in enumerate(names) if key in n.lower()]
        if hit:
            v = heads[hit[0]] - heads[0]
            return GLOBAL_FROM_Z_UP if abs(v[2]) > abs(v[1]) else GLOBAL_FROM_Y_UP
    return GLOBAL_FROM_Y_UP


def metres_per_unit(height: float) -> float:
    if 1.0 <= height <= 3.0 or height <= 0:
        return 1.0
    if 100.0 <= height <= 250.0:
        return 0.01
    return 1.70 / height


def read_bvh(text: str, name: str = "the file", up: str = "auto") -> ClipKeys:
    """Parse a BVH into clip keys at its own frame rate; UserError for a file we cannot use."""
    head, sep, motion = text.partition("MOTION")
    tokens = head.split()
    if not tokens or tokens[0].upper() != "HIERARCHY" or not sep:
        raise UserError(f"{name} is not a BVH file (it must start with HIERARCHY and have MOTION)")
    names: list[str] = []
    parents: list[int] = []
    offsets: list[NDArray[np.float64]] = []
    channels: list[list[str]] = []
    ends: dict[int, NDArray[np.float64]] = {}
    stack: list[int] = []  # joint indices; -2 for an End Site
    pending: int | None = None  # a joint (or -2) waiting for its "{"
    roots = []
    i = 1
    try:
        while i < len(tokens):
            tok = tokens[i]
            up_tok = tok.upper()
            if up_tok in ("ROOT", "JOINT"):
                if up_tok == "ROOT":
                    roots.append(tokens[i + 1])
                    if stack:
                        raise UserError(f"{name}: a ROOT inside another joint")
                parent = next((s for s in reversed(stack) if s >= 0), -1)
                if up_tok == "JOINT" and parent < 0:
                    raise UserError(f"{name}: JOINT {tokens[i + 1]} outside any ROOT")
                names.append(tokens[i + 1])
                parents.append(parent)
                offsets.append(np.zeros(3))
                channels.append([])
                pending = len(names) - 1
                i += 2
            elif up_tok == "END":
                pending = -2
                i += 2
            elif tok == "{":
                if pending is None:
                    raise UserError(f"{name}: a '{{' without a joint before it")
                stack.append(pending)
                pending = None
                i += 1
            elif tok == "}":
                stack.pop()
                i += 1
            elif up_tok == "OFFSET":
                off = np.array([float(x) for x in tokens[i + 1 : i + 4]])
                if off.size != 3:
                    raise ValueError
                if stack[-1] == -2:
                    owner = next(s for s in reversed(stack) if s >= 0)
                    ends[owner] = off
                else:
                    offsets[stack[-1]] = off
                i += 4
            elif up_tok == "CHANNELS":
                count = int(tokens[i + 1])
                chans = tokens[i + 2 : i + 2 + count]
                if len(chans) != count or any(c.lower() not in _CHANNELS for c in chans):
                    raise UserError(f"{name}: joint {names[stack[-1]]} has unknown CHANNELS")
                channels[stack[-1]] = [c.lower() for c in chans]
                i += 2 + count
            else:
                raise UserError(f"{name}: unexpected {tok!r} in the HIERARCHY")
    except (IndexError, ValueError, StopIteration):
        raise UserError(
            f"{name}: the HIERARCHY is malformed (an OFFSET, CHANNELS or brace)"
        ) from None
    if len(roots) != 1:
        raise UserError(
            f"{name} has {len(roots)} skeletons (ROOT {', ROOT '.join(roots)}): keep one and "
            "import again"
            if roots
            else f"{name} has no ROOT joint"
        )
    if stack:
        raise UserError(f"{name}: the HIERARCHY's braces do not close")

    lines = motion.strip().splitlines()
    m_frames = re.match(r"\s*Frames:\s*(\d+)\s*$", lines[0]) if lines else None
    m_time = re.match(r"\s*Frame\s+Time:\s*(\S+)\s*$", lines[1]) if len(lines) > 1 else None
    if not (m_frames and m_time):
        raise UserError(f"{name}: MOTION needs 'Frames: N' and 'Frame Time: T' lines")
    n = int(m_frames.group(1))
    try:
        dt = float(m_time.group(1))
    except ValueError:
        dt = math.nan
    if not (math.isfinite(dt) and dt > 0):
        raise UserError(f"{name}: the Frame Time {m_time.group(1)} is not a positive number")
    if n < 1 or n > MAX_FRAMES:
        raise UserError(f"{name}: {n} frames; a clip needs 1 to {MAX_FRAMES}")
    rows = [ln for ln in lines[2:] if ln.strip()]
    if len(rows) < n:
        raise UserError(f"{name}: MOTION is truncated: {len(rows)} of its {n} frames are there")
    widths = [len(c) for c in channels]
    total = sum(widths)
    try:
        data = [np.array(r.split(), dtype=np.float64) for r in rows[:n]]
    except ValueError:
        raise UserError(f"{name}: MOTION has something that is not a number") from None
    bad = next((k for k, r in enumerate(data) if r.size != total), None)
    if bad is not None:
        raise UserError(
            f"{name}: frame {bad + 1} has {data[bad].size} numbers where the joints declare "
            f"{total} channels"
        )
    values = np.stack(data)
    check_finite(name, values)
    return _keys(names, parents, offsets, channels, ends, values, 1.0 / dt, up)


def _keys(
    names: list[str],
    parents: list[int],
    offsets: list[NDArray[np.float64]],
    channels: list[list[str]],
    ends: dict[int, NDArray[np.float64]],
    values: NDArray[np.float64],
    fps: float,
    up: str,
) -> ClipKeys:
    J, n = len(names), values.shape[0]
    off = np.array(offsets)
    heads = np.zeros((J, 3))
    for j, p in enumerate(parents):
        heads[j] = off[j] + (heads[p] if p >= 0 else 0.0)
    G = _axes(up, heads, names)
    pts = np.concatenate([heads, np.array([heads[j] + e for j, e in ends.items()]).reshape(-1, 3)])
    height = float(np.ptp((pts @ G.T)[:, 2]))
    scale = metres_per_unit(height)
    world = np.empty((n, J, 3, 3))
    pos = np.empty((n, J, 3))
    col = 0
    for j, p in enumerate(parents):
        ch = channels[j]
        block = values[:, col : col + len(ch)]
        col += len(ch)
        rot = [k for k, c in enumerate(ch) if c.endswith("rotation")]
        if rot:
            seq = "".join(ch[k][0].upper() for k in rot)
            R_local = Rotation.from_euler(seq, block[:, rot], degrees=True).as_matrix()
        else:
            R_local = np.broadcast_to(np.eye(3), (n, 3, 3))
        local = np.broadcast_to(off[j], (n, 3)).copy()
        for k, c in enumerate(ch):
            if c.endswith("position"):
                local[:, "xyz".index(c[0])] += block[:, k]
        if p < 0:
            world[:, j] = R_local
            pos[:, j] = local
        else:
            world[:, j] = world[:, p] @ R_local
            pos[:, j] = pos[:, p] + np.einsum("fij,fj->fi", world[:, p], local)
    # into our global frame: W_global = G W G^T (rest rotations are the identity in a BVH)
    Wg = G @ world @ G.T
    heads_g = heads @ G.T * scale
    ends_g = {j: G @ e * scale for j, e in ends.items()}
    quat = Rotation.from_matrix(Wg.reshape(-1, 3, 3)).as_quat().reshape(n, J, 4)
    return ClipKeys(
        joints=list(names),
        parents=list(parents),
        fps=float(fps),
        rest_head_m=heads_g,
        rest_dir_m=rest_directions(parents, heads_g, ends_g, names),
        quat_xyzw=quat.astype(np.float32),
        root_m=(pos[:, 0] @ G.T * scale).astype(np.float32),
    )
