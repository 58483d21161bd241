"""The Python side of the session.* vectors: what web/src/session/document.ts reads from a
session document and how it builds one, in Python, on the server's model. Used by
tests/python/test_vectors.py (KINDS) and shared/vectors/generate_session.py."""

from __future__ import annotations

from typing import Any

import numpy as np
from accmocap import mocap
from accmocap.fields import SENSOR_POSITIONS
from accmocap.session.document import SessionDocument


def read_document(stored: dict[str, Any], t_s: list[float]) -> dict[str, Any]:
    """As document.ts's solveBones, mountingQualityText, keysOf + TwistTrack and playedTake."""
    doc = SessionDocument.model_validate(stored)
    bones = doc.rig.bones if doc.rig else []
    sensor, R, quality, stillness, twist = [], [], [], [], []
    for b in bones:
        cal = doc.mounting_calibrations.get(b.name)
        a = doc.sensor_assignment.get(b.name)
        sensor.append(SENSOR_POSITIONS.index(a.position) if a and cal else -1)
        R.append(np.asarray(cal.R_limb_from_sensor).reshape(9) if cal else np.eye(3).reshape(9))
        if cal:
            s = max(cal.pose_a.std_g, cal.pose_b.std_g)
            stillness.append(s)
            quality.append(
                f"{b.name.replace('_', ' ')}: poses {cal.angle_ab_deg:.1f}° apart (off by "
                f"{cal.angle_error_deg:.1f}°), still to {s:.3f} g"
            )
        keys = sorted((k.t_s, k.twist_rad) for k in doc.twist_keys if k.bone == b.name)
        if keys:
            twist.append(mocap.twist_at([k[0] for k in keys], [k[1] for k in keys], t_s))
        else:
            twist.append(np.zeros(len(t_s)))
    motion = [t.recording_id for t in doc.takes if t.role == "motion"]
    played = doc.active_take or (motion[-1] if motion else None)
    return {
        "bones": [b.name for b in bones],
        "sensor": sensor,
        "R_limb_from_sensor": R,
        "stillness_g": stillness,
        "quality": quality,
        "twist_rad": twist,
        "played_take": played,
        "takes_by_role": {
            role: [t.recording_id for t in doc.takes if t.role == role]
            for role in ("range_sweep", "mounting_calibration", "motion")
        },
        "clip_bone_map": [c.bone_map for c in doc.clips],
        "comments": [c.text for c in doc.comments],
    }


def build_document(inp: dict[str, Any]) -> dict[str, Any]:
    """As the web builds it (emptyDocument, withSerial, withMountings, withTwistKey, withTake),
    validated and dumped by the server's model."""
    rig = inp["rig"]
    cals = {}
    for pose in inp["poses"]:
        bone = next(b for b in rig["bones"] if b["name"] == pose["bone"])
        c = mocap.mounting_calibration(
            pose["samples_a"], pose["samples_b"], bone["expect_a"], bone["expect_b"]
        ).to_dict()
        cals[pose["bone"]] = {**c, "position": inp["assignment"].get(pose["bone"])}
    doc = SessionDocument.model_validate(
        {
            "name": inp["name"],
            "rig": rig,
            "sensor_assignment": {b: {"position": p} for b, p in inp["assignment"].items()},
            "sensor_serials": inp["serials"],
            "mounting_calibrations": cals,
            "twist_keys": inp["twist_keys"],
            "takes": inp["takes"],
            "active_take": inp["active_take"],
            "version": 1,
        }
    )
    return doc.model_dump(mode="json")
