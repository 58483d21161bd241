"""Ground contact (issue 12, item 6): accelerometers measure each bone's direction, not where
the body is, so the root's height is an assumption. Where the skeleton has legs, the assumption
is that the lowest point of the body (a foot, or a hand when crawling) touches the ground,
z = 0, in every frame: the root's height is what puts it there, and a walk walks on the grid
instead of floating at the template's root height. Without legs (an upper body, an arm) the
root stays where the rig puts it. The session document's ``ground_contact`` switches it
(None: on where the rig has legs).

TypeScript twin: web/src/mocap/ground.ts (shared/vectors/mocap.ground_lift).
"""

from __future__ import annotations

import re
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

LEG_BONE = re.compile(r"thigh|shin|leg|foot|calf", re.IGNORECASE)


def has_legs(bone_names: Iterable[str]) -> bool:
    """Whether a rig stands on legs (a bone named thigh, shin, leg, foot or calf)."""
    return any(LEG_BONE.search(n) for n in bone_names)


def ground_contact_on(setting: bool | None, bone_names: Iterable[str]) -> bool:
    """The document's ``ground_contact`` (True, False, or None: where the rig has legs)."""
    return has_legs(bone_names) if setting is None else bool(setting)


def ground_lift_m(start_m: ArrayLike, end_m: ArrayLike) -> NDArray[np.float64]:
    """How far (m, per frame) to raise the whole body so its lowest joint is at z = 0, from
    the chain's start and end positions (..., B, 3) (accmocap.mocap.chain_positions)."""
    s = np.asarray(start_m, dtype=np.float64)
    e = np.asarray(end_m, dtype=np.float64)
    lowest = np.minimum(s[..., 2].min(axis=-1), e[..., 2].min(axis=-1))
    return -lowest


def grounded(
    start_m: ArrayLike, end_m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(start, end) raised (or lowered) per frame so the lowest joint touches the ground."""
    s = np.array(start_m, dtype=np.float64)
    e = np.array(end_m, dtype=np.float64)
    lift = ground_lift_m(s, e)[..., None]
    s[..., 2] += lift
    e[..., 2] += lift
    return s, e
