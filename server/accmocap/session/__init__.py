"""The session document: its typed model (document.py) and the upgrades of stored ones
(migrate.py)."""

from accmocap.session.document import DOCUMENT_VERSION, SessionDocument
from accmocap.session.migrate import migrate, read_stored

__all__ = ["DOCUMENT_VERSION", "SessionDocument", "migrate", "read_stored"]
