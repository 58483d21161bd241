"""Frames in g: each position's serial (the recording's sensor map) -> its newest range
calibration (DESIGN.md section 2.1) -> applied to that position's three columns."""

from __future__ import annotations

from typing import Any

import numpy as np
from sqlalchemy.orm import Session

from accmocap.api.errors import ApiError
from accmocap.api.models import SENSOR_POSITIONS
from accmocap.api.queries import latest_calibration, recording_sensors
from accmocap.storage.models import Recording


def load_range_calibration(data: dict) -> Any:
    """One sensor's range (accmocap.mocap.range_cal.SensorRange) from its stored dict;
    UserError (422) when the dict is not one."""
    from accmocap.mocap.range_cal import SensorRange

    if not isinstance(data, dict):
        raise ApiError(422, "calibration: expected a JSON object with offset_fs, matrix_g_per_fs")
    cal = SensorRange.from_dict({k: v for k, v in data.items() if v is not None})
    if not (np.all(np.isfinite(cal.offset_fs)) and np.all(np.isfinite(cal.matrix_g_per_fs))):
        raise ApiError(422, "calibration: offset_fs and matrix_g_per_fs must be finite numbers")
    return cal


def calibrate_values(db: Session, rec: Recording, values: np.ndarray) -> np.ndarray:
    sensors = recording_sensors(db, rec)
    missing = [pos for pos in SENSOR_POSITIONS if not sensors.get(pos)]
    if missing:
        raise ApiError(
            409,
            f"this recording does not say which sensors made it (no serial for "
            f"{', '.join(missing)}): choose its board on the session page "
            "(“Use board …”), or give the board its five serials",
        )
    out = np.empty_like(values, dtype=np.float64)
    for k, pos in enumerate(SENSOR_POSITIONS):
        serial = sensors[pos] or ""
        row = latest_calibration(db, rec.workspace_id, serial)
        if row is None:
            raise ApiError(
                409,
                f"sensor {serial} (position {pos}) has no range calibration yet: compute it "
                "from a sweep in the calibration wizard (3. Range calibration)",
            )
        made_with = row.calibration.get("data_polarity")
        decoded = (rec.report or {}).get("data_polarity")
        if made_with and decoded and made_with != decoded:
            raise ApiError(
                409,
                f"sensor {serial}'s range calibration was made from a sweep whose data channel "
                f"was decoded as {made_with}, this recording's as {decoded}: applying it would "
                "mirror the sensor; decode both with the same board profile, or calibrate again",
            )
        cal = load_range_calibration(row.calibration)
        out[:, 3 * k : 3 * k + 3] = np.asarray(cal.apply(values[:, 3 * k : 3 * k + 3]))
    return out
