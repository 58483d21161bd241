"""Dependencies as Annotated aliases (the template's deps.py): settings, database sessions,
the blob store, and the three capabilities a route can ask for.

- ``Workspace``: ``/api/w/{workspace_token}/...``, everything of one workspace.
- ``ViewLink`` / ``EditLink``: ``/api/s/{token}/...``, one session (an edit link is also a
  view link; a view link on an ``EditLink`` route answers 403).
- ``EditLinkWorkspace``: the workspace of the session an edit link opens (uploads, the
  recordings list, a take's name and board through a session's edit link: a take lands, and
  is changed, where the session's data is); ``EditLinkBoards`` the same for the workspace's
  boards (a board made or edited on a session page opened by its edit link alone).

An unknown or revoked token is 404 (never 403: a stranger learns nothing about which tokens
exist), answered with ``Cache-Control: no-store``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.orm import Session, sessionmaker

from accmocap.api import queries
from accmocap.api.errors import ApiError
from accmocap.settings import Settings
from accmocap.storage.blobs import LocalBlobStore
from accmocap.storage.models import SessionLink, SessionRow
from accmocap.storage.models import Workspace as WorkspaceRow

SHARED_HEADERS = {"Cache-Control": "no-store", "Referrer-Policy": "no-referrer"}


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_sessions(request: Request) -> sessionmaker[Session]:
    return request.app.state.sessions


def get_db(request: Request) -> Iterator[Session]:
    with request.app.state.sessions() as db:
        yield db


def get_read_db(request: Request) -> Iterator[Session]:
    """A session whose transactions take no write lock (SQLite: a deferred BEGIN)."""
    with request.app.state.read_sessions() as db:
        yield db


def get_blobs(request: Request) -> LocalBlobStore:
    return request.app.state.blobs


SettingsDep = Annotated[Settings, Depends(get_settings)]
SessionsDep = Annotated[sessionmaker[Session], Depends(get_sessions)]
# scope="function": the session (and on SQLite its write lock) ends when the route returns,
# before a file or a stream is sent.
DbDep = Annotated[Session, Depends(get_db, scope="function")]
ReadDbDep = Annotated[Session, Depends(get_read_db, scope="function")]
BlobsDep = Annotated[LocalBlobStore, Depends(get_blobs)]


# -- capabilities ------------------------------------------------------------------------
@dataclass(frozen=True)
class WorkspaceRef:
    """The workspace a request may act on (detached from any database session)."""

    id: str
    name: str
    kind: str


def get_workspace(workspace_token: str, request: Request) -> WorkspaceRef:
    with request.app.state.read_sessions() as db:
        ws = queries.workspace_by_token(db, workspace_token)
        if ws is None:
            raise ApiError(
                404,
                "this workspace link is unknown: open the workspace link your team shares, "
                "or start a new workspace from the app's home page",
                SHARED_HEADERS,
            )
        return WorkspaceRef(id=ws.id, name=ws.name, kind=ws.kind)


@dataclass
class Linked:
    """A session reached through one of its links (rows of the route's database session)."""

    link: SessionLink
    session: SessionRow

    @property
    def can_edit(self) -> bool:
        return self.link.access == "edit"


def _linked(db: Session, token: str) -> Linked:
    found = queries.link_by_token(db, token)
    if found is None:
        raise ApiError(
            404,
            "this link is unknown or was revoked: ask the session's owner for a new one",
            SHARED_HEADERS,
        )
    return Linked(*found)


def view_link(token: str, db: DbDep) -> Linked:
    return _linked(db, token)


def read_view_link(token: str, db: ReadDbDep) -> Linked:
    return _linked(db, token)


def edit_link(token: str, db: DbDep) -> Linked:
    linked = _linked(db, token)
    if not linked.can_edit:
        raise ApiError(403, "this is a view link: it cannot change the session", SHARED_HEADERS)
    return linked


def _edit_link_workspace(token: str, request: Request, refused: str) -> WorkspaceRef:
    """The workspace of the session an edit link opens, read in a short read-only session (a
    tus PATCH streams for minutes: it must hold no database session meanwhile). A view link is
    403 with `refused`."""
    with request.app.state.read_sessions() as db:
        linked = _linked(db, token)
        if not linked.can_edit:
            raise ApiError(403, refused, SHARED_HEADERS)
        ws = db.get(WorkspaceRow, linked.session.workspace_id)
        if ws is None:  # pragma: no cover - a session's workspace goes with its sessions
            raise ApiError(404, "this session's workspace is gone", SHARED_HEADERS)
        return WorkspaceRef(id=ws.id, name=ws.name, kind=ws.kind)


def edit_link_workspace(token: str, request: Request) -> WorkspaceRef:
    return _edit_link_workspace(
        token,
        request,
        "this is a view link: it cannot add or change takes; ask the session's owner for an "
        "edit link",
    )


def edit_link_boards(token: str, request: Request) -> WorkspaceRef:
    return _edit_link_workspace(
        token,
        request,
        "this is a view link: it cannot add or change boards; ask the session's owner for an "
        "edit link",
    )


Workspace = Annotated[WorkspaceRef, Depends(get_workspace)]
EditLinkWorkspace = Annotated[WorkspaceRef, Depends(edit_link_workspace)]
EditLinkBoards = Annotated[WorkspaceRef, Depends(edit_link_boards)]  # the same, for its boards
ViewLink = Annotated[Linked, Depends(view_link)]
ReadViewLink = Annotated[Linked, Depends(read_view_link)]  # for routes that only read
EditLink = Annotated[Linked, Depends(edit_link)]
