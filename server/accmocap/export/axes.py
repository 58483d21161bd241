"""The Y-up frame of BVH and glTF, and how our global frame (DESIGN.md section 2: z up) maps
into it.

Our exports face +Z with the actor's left along +X and up along +Y: glTF's convention ("the
front of an asset faces +Z") and the one Blender's BVH and glTF importers expect (both turn
(X, Y, Z) into Blender's (X, -Z, Y), so the actor faces Blender's front view, -Y). The actor
faces +x in our global frame, with the left along +y: so (X, Y, Z) = (y, z, x), a rotation.
"""

from __future__ import annotations

import numpy as np

# (X, Y, Z)_yup = M @ (x, y, z)_global
M_YUP_FROM_GLOBAL = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
M_GLOBAL_FROM_YUP = M_YUP_FROM_GLOBAL.T

UNITS_PER_M = {"m": 1.0, "cm": 100.0}


def units_scale(units: str) -> float:
    """File units per metre; UserError for an unknown unit."""
    from accmocap.errors import UserError

    try:
        return UNITS_PER_M[units]
    except KeyError:
        raise UserError(f"units must be m or cm, not {units!r}") from None
