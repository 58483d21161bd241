"""A clip on a session's rig: which clip joint drives which session bone (`bone_map`, clip joint
-> session bone), and the session bones' rotations from the clip's keys.

Default mapping by name, case- and punctuation-blind, after stripping a namespace such as
`mixamorig:`: a joint named as a session bone, or as that bone's humanoid name
(accmocap.export.skeleton: torso <-> Spine, right_upper_arm <-> RightArm, ...), or as one of the
common aliases below (CMU's, Mixamo's). Joints that match nothing are left to the user's manual
mapping. A session bone that no joint drives keeps its rest pose.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from accmocap.clips.keys import ClipKeys
from accmocap.export.pose import PoseSource
from accmocap.export.skeleton import HUMANOID_NAMES, humanoid_name, rest_limb_frame

ALIASES = {
    "hip": "Hips",
    "pelvis": "Hips",
    "root": "Hips",
    "abdomen": "Spine",
    "lowerback": "Spine",
    "spine1": "Chest",
    "upperchest": "Chest",
    "chest": "Chest",
    "neck1": "Neck",
    "rcollar": "RightShoulder",
    "rclavicle": "RightShoulder",
    "lcollar": "LeftShoulder",
    "lclavicle": "LeftShoulder",
    "rshldr": "RightArm",
    "rightupperarm": "RightArm",
    "rupperarm": "RightArm",
    "lshldr": "LeftArm",
    "leftupperarm": "LeftArm",
    "lupperarm": "LeftArm",
    "rforearm": "RightForeArm",
    "rightlowerarm": "RightForeArm",
    "lforearm": "LeftForeArm",
    "leftlowerarm": "LeftForeArm",
    "rhand": "RightHand",
    "lhand": "LeftHand",
    "rthigh": "RightUpLeg",
    "rightupperleg": "RightUpLeg",
    "lthigh": "LeftUpLeg",
    "leftupperleg": "LeftUpLeg",
    "rshin": "RightLeg",
    "rightlowerleg": "RightLeg",
    "lshin": "LeftLeg",
    "leftlowerleg": "LeftLeg",
    "rfoot": "RightFoot",
    "lfoot": "LeftFoot",
}


def _norm(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.split(":")[-1].lower())


_BY_NORM = {_norm(k): v for k, v in ALIASES.items()} | {_norm(h): h for h in HUMANOID_NAMES}


def _canonical(name: str) -> str:
    """The humanoid name a joint or bone stands for, normalised (or the name itself)."""
    base = name.split(":")[-1]
    h = humanoid_name(base) or humanoid_name(re.sub(r"[^a-z0-9]+", "_", base.lower()).strip("_"))
    h = h or _BY_NORM.get(_norm(base))
    return _norm(h) if h else _norm(base)


def default_bone_map(joints: Sequence[str], bones: Sequence[str]) -> dict[str, str]:
    """clip joint -> session bone, by name; each bone driven by at most one joint."""
    by_canon: dict[str, str] = {}
    for b in bones:
        by_canon.setdefault(_canonical(b), b)
    out: dict[str, str] = {}
    used: set[str] = set()
    for j in joints:
        b = by_canon.get(_canonical(j))
        if b and b not in used:
            out[j] = b
            used.add(b)
    return out


def rig_rotations(
    keys: ClipKeys, bone_map: Mapping[str, str], bones: Sequence[str], clip_t_s: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(R_global_from_limb (n, B, 3, 3) of the session's bones at clip times, driven (B,))."""
    n, B = clip_t_s.size, len(bones)
    R = np.broadcast_to(np.eye(3), (n, B, 3, 3)).copy()
    driven = np.zeros(B, dtype=bool)
    joint_index = {j: i for i, j in enumerate(keys.joints)}
    # frames at the clip's own rate: the two around t, blended (normalised lerp of quaternions)
    f = np.clip(np.asarray(clip_t_s, float) * keys.fps, 0, keys.frames - 1)
    f0 = np.floor(f).astype(np.int64)
    f1 = np.minimum(f0 + 1, keys.frames - 1)
    w = (f - f0)[:, None]
    for joint, bone in bone_map.items():
        if bone not in bones or joint not in joint_index:
            continue
        j, b = joint_index[joint], list(bones).index(bone)
        q0 = keys.quat_xyzw[f0, j].astype(np.float64)
        q1 = keys.quat_xyzw[f1, j].astype(np.float64)
        q1 = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0, -q1, q1)
        q = (1 - w) * q0 + w * q1
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
        W = Rotation.from_quat(q).as_matrix()
        R[:, b] = W @ rest_limb_frame(keys.rest_dir_m[j])
        driven[b] = True
    return R, driven


def clip_source(
    document: Mapping,
    clip: Mapping,
    keys: ClipKeys,
    take_span_s: tuple[float, float] | None = None,
) -> PoseSource:
    """The clip as a pose source on the session's rig: on the clip's own clock (from 0), or,
    retimed (a time map, or a retiming: accmocap.clips.timemap), on the take's clock, over the
    part of the take the map covers, each time shown at the clip's time warp(t)."""
    from accmocap.clips.timemap import clip_time_map

    rig = document.get("rig") or {}
    bones = [b["name"] for b in rig.get("bones") or []]
    bone_map = dict(clip.get("bone_map") or {})
    _, driven = rig_rotations(keys, bone_map, bones, np.zeros(1))
    warp = clip_time_map(document, clip, take_span_s)
    if warp is None:
        return PoseSource(
            rig, driven, lambda t: rig_rotations(keys, bone_map, bones, t)[0], 0.0, keys.duration_s
        )
    take_t, source_t = warp

    def retimed(t: NDArray[np.float64]) -> NDArray[np.float64]:
        return rig_rotations(keys, bone_map, bones, np.interp(t, take_t, source_t))[0]

    return PoseSource(rig, driven, retimed, float(take_t[0]), float(take_t[-1] - take_t[0]))
