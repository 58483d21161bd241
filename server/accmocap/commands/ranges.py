"""Reading a ranges.json for the commands, with errors a person can act on."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from accmocap.errors import UserError

if TYPE_CHECKING:
    from accmocap.mocap.range_cal import RangeCalibration


def load_ranges(path: Path) -> RangeCalibration:
    """The RangeCalibration in a ranges.json, or a UserError saying what is wrong with it."""
    from accmocap.mocap.range_cal import RangeCalibration

    if not path.exists():
        raise UserError(
            f"no such range calibration: {path} (make one with `accmocap calibrate-range`)"
        )
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UserError(
            f"{path} is not JSON ({exc}): give the ranges.json from calibrate-range"
        ) from None
    return RangeCalibration.from_dict(data)
