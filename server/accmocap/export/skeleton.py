"""The humanoid skeleton every export uses, and how a session's rig maps onto it.

Animation packages recognise a skeleton by its bone names (HumanIK, MotionBuilder, Unity's
Mecanim, Blender's retargeting add-ons): so an export always carries the full humanoid below,
named as they expect, whatever the session's rig template. Template bones drive the humanoid
bones they map to; every other humanoid bone keeps its rest pose relative to its parent.

Mapping of template bones (document.ts TEMPLATES, fixtures/make_demo.py):

| template bone | humanoid bone | note |
| --- | --- | --- |
| pelvis | Hips | the legs template's root |
| torso | Spine (+ Chest) | the torso's length is split evenly between Spine and Chest; Chest follows Spine |
| right_upper_arm, upper_arm | RightArm | the arm's offset from the torso's top becomes RightShoulder |
| right_forearm, forearm | RightForeArm | |
| right_hand, hand | RightHand | |
| left_upper_arm, left_forearm, left_hand | LeftArm, LeftForeArm, LeftHand | |
| right_thigh, right_shin, right_foot | RightUpLeg, RightLeg, RightFoot | |
| left_thigh, left_shin, left_foot | LeftUpLeg, LeftLeg, LeftFoot | |

A bone already named with a humanoid name maps to itself. The rest pose is a T-pose facing +x
of the global frame (DESIGN.md section 2: z up), the actor's left along +y. Each bone's limb
frame at rest (x along the bone, as in DESIGN.md) is `rest_limb_frame(direction)`: z towards the
actor's back for a bone pointing up, towards the front for one pointing down, up for a
horizontal bone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from accmocap.errors import UserError

_X, _Y, _Z = np.eye(3)

# name, parent, default length (m), rest direction (global), default offset (m, in the parent's
# limb frame) from the parent's end; a T-pose 1.75 m tall with the hips' top at 1.0 m.
_HUMANOID: list[tuple[str, str | None, float, NDArray[np.float64], tuple[float, float, float]]] = [
    ("Hips", None, 0.10, _Z, (0.0, 0.0, 0.0)),
    ("Spine", "Hips", 0.25, _Z, (0.0, 0.0, 0.0)),
    ("Chest", "Spine", 0.25, _Z, (0.0, 0.0, 0.0)),
    ("Neck", "Chest", 0.10, _Z, (0.0, 0.0, 0.0)),
    ("Head", "Neck", 0.20, _Z, (0.0, 0.0, 0.0)),
    ("RightShoulder", "Chest", 0.18, -_Y, (0.0, 0.0, 0.0)),
    ("RightArm", "RightShoulder", 0.30, -_Y, (0.0, 0.0, 0.0)),
    ("RightForeArm", "RightArm", 0.27, -_Y, (0.0, 0.0, 0.0)),
    ("RightHand", "RightForeArm", 0.09, -_Y, (0.0, 0.0, 0.0)),
    ("LeftShoulder", "Chest", 0.18, _Y, (0.0, 0.0, 0.0)),
    ("LeftArm", "LeftShoulder", 0.30, _Y, (0.0, 0.0, 0.0)),
    ("LeftForeArm", "LeftArm", 0.27, _Y, (0.0, 0.0, 0.0)),
    ("LeftHand", "LeftForeArm", 0.09, _Y, (0.0, 0.0, 0.0)),
    # the hips' limb x points up: -0.1 along it is down from the hips' top, y is the actor's left
    ("RightUpLeg", "Hips", 0.45, -_Z, (-0.10, -0.10, 0.0)),
    ("RightLeg", "RightUpLeg", 0.43, -_Z, (0.0, 0.0, 0.0)),
    ("RightFoot", "RightLeg", 0.15, _X, (0.0, 0.0, 0.0)),
    ("LeftUpLeg", "Hips", 0.45, -_Z, (-0.10, 0.10, 0.0)),
    ("LeftLeg", "LeftUpLeg", 0.43, -_Z, (0.0, 0.0, 0.0)),
    ("LeftFoot", "LeftLeg", 0.15, _X, (0.0, 0.0, 0.0)),
]
HUMANOID_NAMES = [row[0] for row in _HUMANOID]

TEMPLATE_TO_HUMANOID = {
    "pelvis": "Hips",
    "torso": "Spine",
    "right_upper_arm": "RightArm",
    "upper_arm": "RightArm",
    "right_forearm": "RightForeArm",
    "forearm": "RightForeArm",
    "right_hand": "RightHand",
    "hand": "RightHand",
    "left_upper_arm": "LeftArm",
    "left_forearm": "LeftForeArm",
    "left_hand": "LeftHand",
    "right_thigh": "RightUpLeg",
    "right_shin": "RightLeg",
    "right_foot": "RightFoot",
    "left_thigh": "LeftUpLeg",
    "left_shin": "LeftLeg",
    "left_foot": "LeftFoot",
}
# A template bone whose length covers a humanoid bone and its only child (collinear).
_SPLIT = {"Spine": "Chest"}
# A humanoid bone between a mapped parent and a mapped child: the child's rig offset becomes it.
_BRIDGE = {"RightArm": "RightShoulder", "LeftArm": "LeftShoulder"}


def humanoid_name(bone: str) -> str | None:
    """The humanoid name of a template bone (or of a bone already named so), else None."""
    if bone in HUMANOID_NAMES:
        return bone
    return TEMPLATE_TO_HUMANOID.get(bone.lower())


def rest_limb_frame(direction: NDArray[np.float64]) -> NDArray[np.float64]:
    """R_global_from_limb at rest of a bone along `direction` (global frame, facing +x)."""
    x = np.asarray(direction, dtype=np.float64)
    x = x / np.linalg.norm(x)
    if x[2] > 0.7:
        z = -_X  # up (spine, neck): z to the back, as the torso's pose H has it
    elif x[2] < -0.7:
        z = _X  # down (legs): z to the front
    else:
        z = _Z  # horizontal (arms, feet): z up
    z = z - x * (z @ x)
    z = z / np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


@dataclass
class Skeleton:
    """The export skeleton in the rig's convention (accmocap.mocap.chain): per bone its parent,
    length, offset from the parent's end in the parent's limb frame, limb frame at rest."""

    names: list[str]
    parents: list[int]  # parents[i] < i, or -1 for the root
    length_m: NDArray[np.float64]  # (B,)
    offset_m: NDArray[np.float64]  # (B, 3), in the parent's limb frame
    root_m: NDArray[np.float64]  # (3,), the root's head, global
    R_rest: NDArray[np.float64]  # (B, 3, 3), R_global_from_limb at rest
    source: list[int]  # per bone: the index of the rig bone driving it, or -1 (rest)

    def rest_heads(self) -> NDArray[np.float64]:
        """(B, 3) head positions at rest, global, metres."""
        from accmocap.mocap.chain import chain_positions

        start, _ = chain_positions(
            self.R_rest, self.parents, self.length_m, self.offset_m, self.root_m
        )
        return start

    def rest_offsets_global(self) -> NDArray[np.float64]:
        """(B, 3) from each bone's parent's head to its own head at rest (the root: its head)."""
        heads = self.rest_heads()
        out = heads.copy()
        for i, p in enumerate(self.parents):
            if p >= 0:
                out[i] = heads[i] - heads[p]
        return out

    def end_sites_global(self) -> dict[int, NDArray[np.float64]]:
        """For every bone without children: the vector from its head to its tip, at rest."""
        has_child = {p for p in self.parents if p >= 0}
        return {
            i: self.length_m[i] * self.R_rest[i][:, 0]
            for i in range(len(self.names))
            if i not in has_child
        }


def humanoid_skeleton(rig: dict | None) -> Skeleton:
    """The humanoid, sized and placed after a session's rig (its `rig` dict), with each bone's
    driving rig bone; UserError when a rig bone has no humanoid name."""
    rig_bones = list((rig or {}).get("bones") or [])
    names = list(HUMANOID_NAMES)
    index = {n: i for i, n in enumerate(names)}
    parents = [index[p] if p else -1 for _, p, _, _, _ in _HUMANOID]
    length = np.array([row[2] for row in _HUMANOID])
    offset = np.array([row[4] for row in _HUMANOID], dtype=np.float64)
    R_rest = np.stack([rest_limb_frame(row[3]) for row in _HUMANOID])
    source = [-1] * len(names)
    rig_names = [b.get("name", "") for b in rig_bones]
    unknown = [n for n in rig_names if humanoid_name(n) is None]
    if unknown:
        raise UserError(
            f"rig bone(s) {', '.join(repr(n) for n in unknown)} have no humanoid name: name them "
            f"after the templates (torso, right_upper_arm, ...) or as {', '.join(names[:5])}, ..."
        )
    for r, bone in enumerate(rig_bones):
        h = humanoid_name(bone["name"])
        assert h is not None
        i = index[h]
        if source[i] != -1:
            raise UserError(
                f"rig bones {rig_names[source[i]]!r} and {bone['name']!r} both map to {h}"
            )
        source[i] = r
        L = float(bone.get("length_m", length[i]))
        if h in _SPLIT:
            length[i] = length[index[_SPLIT[h]]] = L / 2
        else:
            length[i] = L
        off = np.asarray(bone.get("offset_m") or (0.0, 0.0, 0.0), dtype=np.float64)
        parent_name = bone.get("parent")
        if h in _BRIDGE and parent_name and np.linalg.norm(off) > 1e-6:
            # the rig's arm offset from the torso's top is the shoulder (clavicle) bone
            b = index[_BRIDGE[h]]
            length[b] = float(np.linalg.norm(off))
            parent_R = R_rest[parents[b]]
            R_rest[b] = rest_limb_frame(parent_R @ off)
            offset[i] = 0.0
        elif parent_name:
            offset[i] = off
    # Place the root so that the rig's root bone starts where the rig puts it.
    root_m = np.asarray((rig or {}).get("root_m") or (0.0, 0.0, 1.0), dtype=np.float64)
    skel = Skeleton(names, parents, length, offset, np.zeros(3), R_rest, source)
    rig_root = next((r for r, b in enumerate(rig_bones) if not b.get("parent")), None)
    if rig_root is None:
        skel.root_m = root_m - np.array([0.0, 0.0, length[0]])  # no rig: Spine at root_m
        return skel
    target = root_m + np.asarray(rig_bones[rig_root].get("offset_m") or (0, 0, 0), float)
    heads = skel.rest_heads()
    skel.root_m = target - heads[source.index(rig_root)]
    return skel
