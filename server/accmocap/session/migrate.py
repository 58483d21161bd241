"""Upgrades of stored session documents to the current version (accmocap.session.document).

``migrate`` runs before every validation of a document, so a stored document of an older version
is read in the current form and stored in it on the next write; a client that still sends the old
form is upgraded the same way. ``read_stored`` is for documents already in the database: one that
does not validate even after the upgrade (the untyped era accepted anything) loses only the parts
that are wrong, never the whole session, and the loss is logged.

Version 0 (no ``version`` key) is every document written before the document was typed:
- ``recordings`` with ``take_recording_id`` / ``calibration_recording_id`` became ``takes`` with
  roles and ``active_take``;
- the web wrote a mounting calibration's R_limb_from_sensor as 9 numbers and its poses'
  ``stdG`` / ``magnitudeErrorG``; Python wrote 3 rows and ``std_g`` / ``magnitude_error_g``,
  which is the one shape now (the demo showed "still to 0.000 g" because the web read ``stdG``);
- ``peak_markers`` was never filled: dropped; a blank sensor serial means none.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from pydantic import ValidationError

log = logging.getLogger("accmocap.session")

Migration = Callable[[dict[str, Any]], dict[str, Any]]
MAX_SALVAGE_ROUNDS = 8  # each round drops every part the last validation named


def _pose_v0(pose: Any) -> Any:
    if not isinstance(pose, dict):
        return pose
    out = dict(pose)
    for old, new in (("stdG", "std_g"), ("magnitudeErrorG", "magnitude_error_g")):
        if old in out:
            out.setdefault(new, out.pop(old))
    return out


def _mounting_v0(cal: Any) -> Any:
    if not isinstance(cal, dict):
        return cal
    out = dict(cal)
    R = out.get("R_limb_from_sensor")
    if isinstance(R, list) and len(R) == 9 and not any(isinstance(x, list) for x in R):
        out["R_limb_from_sensor"] = [R[0:3], R[3:6], R[6:9]]
    for key in ("pose_a", "pose_b"):
        if key in out:
            out[key] = _pose_v0(out[key])
    return out


def _v0_to_v1(doc: dict[str, Any]) -> dict[str, Any]:
    out = dict(doc)
    # what is not in the old shape stays, so validation names it (a write is refused)
    recordings = out.pop("recordings") if isinstance(out.get("recordings"), list) else None
    take = out.pop("take_recording_id", None)
    calibration = out.pop("calibration_recording_id", None)
    if "takes" not in out and recordings is not None:
        takes = []
        for rid in recordings:
            role = "mounting_calibration" if rid == calibration and rid != take else "motion"
            takes.append({"recording_id": rid, "role": role})
        out["takes"] = takes
    if take is not None:
        out.setdefault("active_take", take)
    out.pop("peak_markers", None)
    cals = out.get("mounting_calibrations")
    if isinstance(cals, dict):
        out["mounting_calibrations"] = {bone: _mounting_v0(c) for bone, c in cals.items()}
    serials = out.get("sensor_serials")
    if isinstance(serials, dict):
        out["sensor_serials"] = {
            p: s for p, s in serials.items() if not (isinstance(s, str) and not s.strip())
        }
    out["version"] = 1
    return out


# version -> the step that takes a document of that version to the next one
MIGRATIONS: dict[int, Migration] = {0: _v0_to_v1}


def migrate(doc: dict[str, Any]) -> dict[str, Any]:
    """The document in the current version's form (a new dict; the input is not changed).
    A version this server does not know is left as it is (validation then says so)."""
    version = doc.get("version", 0)
    while isinstance(version, int) and not isinstance(version, bool) and version in MIGRATIONS:
        doc = MIGRATIONS[version](doc)
        version = doc["version"]
    return doc


def _drop(doc: dict[str, Any], locs: list[tuple[int | str, ...]]) -> list[tuple[int | str, ...]]:
    """Remove what the errors point at: the list item or dict entry right under a top-level
    field (one bad twist key, not all of them), or else the top-level field itself. Answers
    what was removed."""
    items: dict[str, set[int | str]] = {}
    fields: set[str] = set()
    for loc in locs:
        if not loc or not isinstance(loc[0], str) or loc[0] not in doc:
            continue
        value = doc[loc[0]]
        if len(loc) >= 2 and (
            (isinstance(value, list) and isinstance(loc[1], int) and loc[1] < len(value))
            or (isinstance(value, dict) and loc[1] in value)
        ):
            items.setdefault(loc[0], set()).add(loc[1])
        else:
            fields.add(loc[0])
    removed: list[tuple[int | str, ...]] = []
    for field, keys in items.items():
        if field in fields:
            continue
        value = doc[field]
        if isinstance(value, list):
            doc[field] = [v for i, v in enumerate(value) if i not in keys]
        else:
            doc[field] = {k: v for k, v in value.items() if k not in keys}
        removed += [(field, k) for k in keys]
    for field in fields:
        del doc[field]
        removed.append((field,))
    return removed


def read_stored(data: dict[str, Any]) -> Any:
    """A stored document as a SessionDocument: upgraded, and if parts of it are invalid, without
    them (logged), so an old session always opens."""
    from accmocap.session.document import SessionDocument

    doc = migrate(data)
    for _ in range(MAX_SALVAGE_ROUNDS):
        try:
            return SessionDocument.model_validate(doc)
        except ValidationError as e:
            dropped = _drop(doc, [tuple(err["loc"]) for err in e.errors()])
            if not dropped:
                break
            log.warning("stored session document: dropped invalid parts %s", dropped)
    log.warning("stored session document could not be salvaged; answering an empty one")
    return SessionDocument(name=str(doc.get("name", ""))[:255])
