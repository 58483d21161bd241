"""The typed session document: what it refuses, and how stored documents of the untyped era
(version 0) are upgraded on read, the demo's among them."""

from __future__ import annotations

import json

import numpy as np
import pytest
from accmocap.mocap import mounting_calibration
from accmocap.session import DOCUMENT_VERSION, SessionDocument, migrate, read_stored
from pydantic import ValidationError
from tests.conftest import REPO

ROTATION = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
POSE = {"mean": [0.0, 0.0, -1.0], "std_g": 0.002, "magnitude_error_g": 0.001, "samples": 60}


def web_written_v0() -> dict:
    """What the web stored before the document was typed: its own names for a calibration."""
    return {
        "name": "old web session",
        "rig": {
            "template": "one_arm",
            "root_m": [0, -0.18, 1.5],
            "bones": [
                {"name": "upper_arm", "parent": None, "length_m": 0.3, "offset_m": [0, 0, 0]}
            ],
        },
        "sensor_assignment": {"upper_arm": {"position": "s2"}},
        "sensor_serials": {"s2": "A-1", "s3": ""},
        "mounting_calibrations": {
            "upper_arm": {
                "R_limb_from_sensor": [x for row in ROTATION for x in row],  # flat, 9
                "angle_ab_deg": 90.2,
                "angle_error_deg": 0.2,
                "pose_a": {
                    "mean": [0, 0, -1],
                    "stdG": 0.004,
                    "magnitudeErrorG": 0.01,
                    "samples": 60,
                },
                "pose_b": {"mean": [1, 0, 0], "stdG": 0.002, "magnitudeErrorG": 0.0, "samples": 60},
                "expect_a": [0, 0, -1],
                "expect_b": [1, 0, 0],
                "problems": [],
                "position": "s2",
            }
        },
        "twist_keys": [{"bone": "upper_arm", "t_s": 1.0, "twist_rad": 0.5}],
        "peak_markers": [],
        "recordings": ["cal", "wave", "live"],
        "take_recording_id": "wave",
        "calibration_recording_id": "cal",
        "smoothing_hz": 4,
    }


def test_a_web_written_version_0_document_reads_in_the_one_shape():
    doc = SessionDocument.model_validate(web_written_v0())
    assert doc.version == DOCUMENT_VERSION == 1
    cal = doc.mounting_calibrations["upper_arm"]
    assert [list(r) for r in cal.R_limb_from_sensor] == ROTATION
    # the stillness the wizard shows: 0.004 g, where the old demo showed 0.000
    assert max(cal.pose_a.std_g, cal.pose_b.std_g) == 0.004
    assert [(t.recording_id, t.role) for t in doc.takes] == [
        ("cal", "mounting_calibration"),
        ("wave", "motion"),
        ("live", "motion"),
    ]
    assert doc.active_take == "wave" and doc.smoothing_hz == 4.0
    assert doc.sensor_serials.s2 == "A-1" and doc.sensor_serials.s3 is None  # blank: none
    assert doc.rig.bones[0].expect_b == (1.0, 0.0, 0.0)  # the default pose V


def test_the_demo_documents_of_before_are_upgraded():
    old = json.loads((REPO / "fixtures" / "demo" / "demo.json").read_text())["document"]
    old = {k: v for k, v in old.items() if k not in ("version", "takes", "active_take")}
    old.update(recordings=["c", "w"], calibration_recording_id="c", take_recording_id="w")
    doc = read_stored(old)
    assert [t.role for t in doc.takes] == ["mounting_calibration", "motion"]
    assert doc.active_take == "w" and len(doc.mounting_calibrations) == 5
    assert all(c.pose_a.std_g > 0 for c in doc.mounting_calibrations.values())


def test_migration_leaves_a_current_document_alone_and_does_not_change_its_input():
    v0 = web_written_v0()
    before = json.dumps(v0, sort_keys=True)
    once = migrate(v0)
    assert json.dumps(v0, sort_keys=True) == before
    assert migrate(once) == once


def test_a_stored_document_with_bad_parts_opens_without_them():
    stored = web_written_v0()
    stored["twist_keys"].append({"bone": "upper_arm", "t_s": "later", "twist_rad": 0})
    stored["rig"]["bones"].append({"name": "forearm", "parent": "nobody", "length_m": 0.27})
    stored["future_field"] = {"from": "a newer web"}
    doc = read_stored(stored)
    assert len(doc.twist_keys) == 1  # the good key stays
    assert doc.rig is None  # a rig with an orphan bone is dropped: the wizard offers a template
    assert len(doc.mounting_calibrations) == 1 and doc.name == "old web session"


@pytest.mark.parametrize(
    ("change", "where"),
    [
        ({"twist_kyes": []}, "twist_kyes"),
        ({"rig": {"bones": [{"name": "a", "parent": "b", "length_m": 1}]}}, "listed before it"),
        ({"comments": [{"id": "c", "t_s": 0, "text": "x" * 2001, "created_at": "2026-01-01T00:00:00Z"}]}, "2000"),
        ({"version": 7}, "update accmocap"),
        ({"mounting_calibrations": {"a": {"R_limb_from_sensor": [[2, 0, 0], [0, 1, 0], [0, 0, 1]],
          "angle_ab_deg": 90, "angle_error_deg": 0, "pose_a": POSE, "pose_b": POSE}}}, "not a rotation"),
        ({"clips": [{"id": "k", "format": "bvh", "fps": 30, "frames": 2, "duration_s": 1,
          "time_map": {"take": "r", "method": "dtw", "take_t": [0, 1], "source_t": [1, 0]}}]}, "monotone"),
    ],
)  # fmt: skip
def test_writes_are_refused_with_the_field_named(change, where):
    with pytest.raises(ValidationError, match=where):
        SessionDocument.model_validate({"version": 1, **change})


def test_a_python_calibration_is_stored_as_it_is():
    rng = np.random.default_rng(1)
    c = mounting_calibration(
        [0, 0, -1] + rng.normal(scale=0.002, size=(30, 3)),
        [1, 0, 0] + rng.normal(scale=0.002, size=(30, 3)),
    ).to_dict()
    doc = SessionDocument.model_validate({"mounting_calibrations": {"arm": c}, "version": 1})
    stored = doc.model_dump(mode="json")["mounting_calibrations"]["arm"]
    assert {k: stored[k] for k in c} == json.loads(json.dumps(c))
