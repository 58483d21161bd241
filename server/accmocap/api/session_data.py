"""What the export and clip routes both read of a session: its document in the current form,
the take it plays, its clips and their keys (shared here, so routers never import each other)."""

from __future__ import annotations

from accmocap.api.deps import SHARED_HEADERS
from accmocap.api.errors import ApiError
from accmocap.clips.keys import ClipKeys, clip_key
from accmocap.storage.blobs import LocalBlobStore
from accmocap.storage.models import SessionRow


def stored_document(s: SessionRow) -> dict:
    """The session's document in the current form (an older stored one upgraded), as JSON."""
    from accmocap.session.migrate import read_stored

    return read_stored(dict(s.document or {})).model_dump(mode="json")


def played_take(doc: dict) -> str | None:
    """The take the session page plays (web/src/session/document.ts playedTake)."""
    motion = [t["recording_id"] for t in doc["takes"] if t["role"] == "motion"]
    every = [t["recording_id"] for t in doc["takes"]]
    return doc.get("active_take") or (motion or every or [None])[-1]


def clip_entry(doc: dict, clip_id: str) -> dict:
    for c in doc.get("clips") or []:
        if isinstance(c, dict) and c.get("id") == clip_id:
            return c
    raise ApiError(404, f"this session has no clip {clip_id[:64]!r}", SHARED_HEADERS)


def load_keys(blobs: LocalBlobStore, session_id: str, clip_id: str) -> ClipKeys:
    path = blobs.local_path(clip_key(session_id, clip_id))
    if not path.is_file():
        raise ApiError(
            404, f"the keys of clip {clip_id[:64]!r} are gone: import it again", SHARED_HEADERS
        )
    return ClipKeys.from_bytes(path.read_bytes())
