"""Sessions and their share links.

``POST /api/w/{workspace_token}/sessions`` makes a session in that workspace and two links
(edit, view). Everything else goes
through a link's token: ``/api/s/{token}``. Writes need ``If-Match`` with the ETag of the
version they were based on (428 without, 412 when another editor got there first), so two
editors never overwrite each other unknowingly. Tokens are stored as SHA-256 only; a revoked
or unknown token is 404 (not 403: a stranger learns nothing about which tokens exist).
"""

from __future__ import annotations

import base64
import hmac
import json
from typing import Annotated

from fastapi import APIRouter, Header, Response
from sqlalchemy import func, select, update
from sqlalchemy.orm import Session

from accmocap.api import queries
from accmocap.api.deps import (
    SHARED_HEADERS,
    DbDep,
    EditLink,
    ReadDbDep,
    ReadViewLink,
    SettingsDep,
    Workspace,
)
from accmocap.api.errors import ApiError
from accmocap.api.models import (
    ErrorBody,
    LinkCreate,
    LinkCreated,
    LinkList,
    LinkPublic,
    SessionCreate,
    SessionCreated,
    SessionDocument,
    SessionPublic,
    SessionRename,
    SessionSummary,
    SessionSummaryList,
    SessionUpdate,
)
from accmocap.api.openapi_links import MINTED_LINKS, session_links
from accmocap.api.tokens import hash_token
from accmocap.session.migrate import read_stored
from accmocap.storage.models import SessionLink, SessionRow, looks_like_id, utcnow

router = APIRouter(tags=["sessions"])
MAX_DOCUMENT_BYTES = 4 * 1024 * 1024  # bytes of a session document's JSON
NOT_FOUND = {"model": ErrorBody, "description": "unknown or revoked link"}
FORBIDDEN = {"model": ErrorBody, "description": "a view link cannot change the session"}


def _etag(version: int) -> str:
    return f'"{version}"'


def _check_size(document: SessionDocument) -> dict:
    """The document as stored JSON; 422 for NaN, 413 past the size limit."""
    data = document.model_dump(mode="json")
    try:
        text = json.dumps(data, allow_nan=False)
    except ValueError:
        raise ApiError(422, "document: NaN and infinity are not JSON numbers; send null") from None
    if len(text) > MAX_DOCUMENT_BYTES:
        raise ApiError(413, f"the session document is over {MAX_DOCUMENT_BYTES} bytes")
    return data


def _link_public(link: SessionLink) -> LinkPublic:
    return LinkPublic(
        id=link.id,
        access=link.access,
        label=link.label,
        created_at=link.created_at,
        revoked_at=link.revoked_at,
    )


def _links(db: Session, session_id: str) -> list[LinkPublic]:
    rows = db.scalars(
        select(SessionLink)
        .where(SessionLink.session_id == session_id)
        .order_by(SessionLink.created_at, SessionLink.id)
    ).all()
    return [_link_public(r) for r in rows]


def _session_public(db: Session, link: SessionLink, s: SessionRow) -> SessionPublic:
    return SessionPublic(
        id=s.id,
        access=link.access,
        version=s.version,
        created_at=s.created_at,
        updated_at=s.updated_at,
        document=read_stored(s.document),  # older versions are upgraded on read
        links=_links(db, s.id) if link.access == "edit" else None,
        workspace_id=s.workspace_id if link.access == "edit" else None,
    )


@router.post(
    "/w/{workspace_token}/sessions",
    status_code=201,
    response_model=SessionCreated,
    responses={
        201: {"links": session_links("edit_token", "view_token")},
        404: {"model": ErrorBody, "description": "unknown workspace"},
        413: {"model": ErrorBody, "description": "document too large"},
        507: {"model": ErrorBody, "description": "the workspace's session quota is full"},
    },
)
def create_session(
    body: SessionCreate,
    workspace: Workspace,
    settings: SettingsDep,
    db: DbDep,
    response: Response,
) -> SessionCreated:
    """A new session in the workspace, with one edit link and one view link (their tokens
    are shown once)."""
    queries.check_session_quota(db, settings, workspace.id)
    data = _check_size(body.document)
    row, (edit, edit_token), (view, view_token) = queries.new_session(db, workspace.id, data)
    queries.give_board(db, workspace.id, body.document.board, queries.session_recording_ids(data))
    db.commit()
    response.headers.update(SHARED_HEADERS)
    response.headers["ETag"] = _etag(row.version)
    return SessionCreated(
        id=row.id,
        version=row.version,
        edit_token=edit_token,
        view_token=view_token,
        edit_link_id=edit.id,
        view_link_id=view.id,
    )


# -- the workspace's list -------------------------------------------------------------------
WORKSPACE_LINK_LABEL = "workspace"


def workspace_edit_token(workspace_token: str, session_id: str, generation: int = 0) -> str:
    """The workspace's own edit link to one of its sessions, derived from the workspace token
    (HMAC-SHA256), so it is never stored: only whoever holds the workspace can make it.
    ``generation`` counts the times its owner asked for a new one after revoking it (0: the
    first, the form from before revocation was kept)."""
    message = b"session-edit:" + session_id.encode()
    if generation:
        message += b":" + str(generation).encode()
    mac = hmac.new(workspace_token.encode(), message, "sha256")
    return base64.urlsafe_b64encode(mac.digest()).rstrip(b"=").decode()


def _summary(row: SessionRow, edit_token: str | None) -> SessionSummary:
    doc = read_stored(row.document)
    return SessionSummary(
        id=row.id,
        name=doc.name,
        takes=len(doc.takes),
        demo=doc.demo,
        board=doc.board,
        created_at=row.created_at,
        updated_at=row.updated_at,
        edit_token=edit_token,
    )


def _workspace_session(db: Session, workspace_id: str, session_id: str) -> SessionRow:
    row = db.get(SessionRow, session_id) if looks_like_id(session_id) else None
    if row is None or row.workspace_id != workspace_id:
        raise ApiError(404, f"no session {session_id[:64]!r} in this workspace: it may be deleted")
    return row


def _edit_tokens(
    db: Session, workspace_token: str, rows: list[SessionRow], renew: bool = False
) -> dict[str, str | None]:
    """Each session's workspace edit link: made the first time the session is listed; None
    once it was revoked (a revoked link stays revoked), unless ``renew``: the owner asked for
    a new one, which is the next generation (the revoked token never comes back). Not
    committed."""
    if not rows:
        return {}
    links: dict[str, list[SessionLink]] = {r.id: [] for r in rows}
    for link in db.scalars(select(SessionLink).where(SessionLink.session_id.in_(list(links)))):
        links[link.session_id].append(link)
    tokens: dict[str, str | None] = {}
    for row in rows:
        by_hash = {link.token_hash: link for link in links[row.id]}
        # every generation made a link, so there are at most as many as the session has links
        generation, newest = -1, None
        for g in range(len(by_hash) + 1):
            found = by_hash.get(hash_token(workspace_edit_token(workspace_token, row.id, g)))
            if found is not None:
                generation, newest = g, found
        if newest is not None and newest.revoked_at is None:
            tokens[row.id] = workspace_edit_token(workspace_token, row.id, generation)
        elif newest is None or renew:
            token = workspace_edit_token(workspace_token, row.id, generation + 1)
            db.add(
                SessionLink(
                    session_id=row.id,
                    token_hash=hash_token(token),
                    access="edit",
                    label=WORKSPACE_LINK_LABEL,
                )
            )
            tokens[row.id] = token
        else:
            tokens[row.id] = None
    return tokens


@router.get(
    "/w/{workspace_token}/sessions",
    response_model=SessionSummaryList,
    responses={404: {"model": ErrorBody, "description": "unknown workspace"}},
)
def list_sessions(
    workspace_token: str, workspace: Workspace, db: DbDep, response: Response
) -> SessionSummaryList:
    """The workspace's sessions, the last changed first: name, takes, last change and the
    workspace's own edit link to each (``/s/<edit_token>`` opens it; null once that link was
    revoked: ``POST .../sessions/{id}/edit-link`` makes a new one)."""
    rows = list(
        db.scalars(
            select(SessionRow)
            .where(SessionRow.workspace_id == workspace.id)
            .order_by(SessionRow.updated_at.desc(), SessionRow.id.desc())
        )
    )
    tokens = _edit_tokens(db, workspace_token, rows)
    db.commit()
    response.headers.update(SHARED_HEADERS)
    return SessionSummaryList(items=[_summary(r, tokens[r.id]) for r in rows])


@router.patch(
    "/w/{workspace_token}/sessions/{session_id}",
    response_model=SessionSummary,
    responses={404: {"model": ErrorBody, "description": "no such session here"}},
)
def rename_session(
    workspace_token: str,
    session_id: str,
    body: SessionRename,
    workspace: Workspace,
    db: DbDep,
    response: Response,
) -> SessionSummary:
    """Rename one of the workspace's sessions (a new version of its document)."""
    row = _workspace_session(db, workspace.id, session_id)
    doc = read_stored(row.document).model_copy(update={"name": body.name})
    row.document = _check_size(doc)
    row.version += 1
    row.updated_at = utcnow()
    tokens = _edit_tokens(db, workspace_token, [row])
    db.commit()
    response.headers.update(SHARED_HEADERS)
    return _summary(row, tokens[row.id])


@router.post(
    "/w/{workspace_token}/sessions/{session_id}/edit-link",
    response_model=SessionSummary,
    responses={404: {"model": ErrorBody, "description": "no such session here"}},
)
def renew_workspace_edit_link(
    workspace_token: str, session_id: str, workspace: Workspace, db: DbDep, response: Response
) -> SessionSummary:
    """A new workspace edit link to one of the workspace's sessions, after its last one was
    revoked (the listing never makes one again by itself); the live one if it has one."""
    row = _workspace_session(db, workspace.id, session_id)
    tokens = _edit_tokens(db, workspace_token, [row], renew=True)
    db.commit()
    response.headers.update(SHARED_HEADERS)
    return _summary(row, tokens[row.id])


@router.delete(
    "/w/{workspace_token}/sessions/{session_id}",
    status_code=204,
    responses={404: {"model": ErrorBody, "description": "no such session here"}},
)
def delete_workspace_session(session_id: str, workspace: Workspace, db: DbDep) -> Response:
    """Delete one of the workspace's sessions and all its links (its recordings stay)."""
    row = _workspace_session(db, workspace.id, session_id)
    for link in db.scalars(select(SessionLink).where(SessionLink.session_id == row.id)).all():
        db.delete(link)
    db.delete(row)
    db.commit()
    return Response(status_code=204, headers=SHARED_HEADERS)


@router.get("/s/{token}", response_model=SessionPublic, responses={404: NOT_FOUND})
def read_session(linked: ReadViewLink, db: ReadDbDep, response: Response) -> SessionPublic:
    """The session document, the link's access (edit or view) and its ETag."""
    link, s = linked.link, linked.session
    response.headers.update(SHARED_HEADERS)
    response.headers["ETag"] = _etag(s.version)
    return _session_public(db, link, s)


@router.delete("/s/{token}", status_code=204, responses={403: FORBIDDEN, 404: NOT_FOUND})
def delete_session(linked: EditLink, db: DbDep) -> Response:
    """Delete the session and every link to it (an edit link's right): its links answer 404
    from now on. Its recordings stay (other sessions may use them)."""
    s = linked.session
    for row in db.scalars(select(SessionLink).where(SessionLink.session_id == s.id)).all():
        db.delete(row)
    db.delete(s)
    db.commit()
    return Response(status_code=204, headers=SHARED_HEADERS)


def _if_match_versions(if_match: str) -> list[str]:
    return [tag.strip() for tag in if_match.split(",") if tag.strip()]


@router.put(
    "/s/{token}",
    response_model=SessionPublic,
    responses={
        403: FORBIDDEN,
        404: NOT_FOUND,
        412: {"model": ErrorBody, "description": "the session changed since that ETag"},
        413: {"model": ErrorBody, "description": "document too large"},
        428: {"model": ErrorBody, "description": "If-Match is required"},
    },
)
def replace_session(
    body: SessionUpdate,
    linked: EditLink,
    db: DbDep,
    response: Response,
    if_match: Annotated[str | None, Header(alias="If-Match")] = None,
) -> SessionPublic:
    """Replace the document. Send ``If-Match`` with the ETag you read."""
    link, s = linked.link, linked.session
    if not if_match:
        raise ApiError(
            428, "send If-Match with the ETag of the version you edited (from GET)", SHARED_HEADERS
        )
    tags = _if_match_versions(if_match)
    current = s.version
    if "*" in tags:
        expected = current
    else:
        matching = [t for t in tags if t == _etag(current)]
        if not matching:
            raise ApiError(
                412,
                f"the session changed since you read it (it is at version {current}): "
                "reload it, merge your change and save again",
                {**SHARED_HEADERS, "ETag": _etag(current)},
            )
        expected = current
    # comments have their own routes (accmocap.api.routes.comments): a PUT keeps the stored ones
    stored_comments = read_stored(s.document).comments
    data = _check_size(body.document.model_copy(update={"comments": stored_comments}))
    # The version guard in the UPDATE itself: of two editors racing on one version, exactly
    # one matches a row; the other gets 412 and loses nothing it cannot re-apply.
    result = db.execute(
        update(SessionRow)
        .where(SessionRow.id == s.id, SessionRow.version == expected)
        .values(document=data, version=SessionRow.version + 1, updated_at=utcnow())
    )
    if result.rowcount != 1:
        db.rollback()
        fresh = db.scalar(select(SessionRow.version).where(SessionRow.id == s.id))
        raise ApiError(
            412,
            "another editor saved first: reload the session, merge your change and save again",
            {**SHARED_HEADERS, "ETag": _etag(fresh or current)},
        )
    # takes added to a session with a board are given it (those that have none yet)
    queries.give_board(db, s.workspace_id, body.document.board, queries.session_recording_ids(data))
    db.commit()
    db.refresh(s)
    response.headers.update(SHARED_HEADERS)
    response.headers["ETag"] = _etag(s.version)
    return _session_public(db, link, s)


@router.get("/s/{token}/links", response_model=LinkList, responses={403: FORBIDDEN, 404: NOT_FOUND})
def list_links(linked: EditLink, db: DbDep, response: Response) -> LinkList:
    """The session's links (edit links only); tokens are never shown again."""
    response.headers.update(SHARED_HEADERS)
    return LinkList(items=_links(db, linked.session.id))


@router.post(
    "/s/{token}/links",
    status_code=201,
    response_model=LinkCreated,
    responses={201: {"links": MINTED_LINKS}, 403: FORBIDDEN, 404: NOT_FOUND},
)
def create_link(body: LinkCreate, linked: EditLink, db: DbDep, response: Response) -> LinkCreated:
    """Mint another link (view by default); its token is in this answer only."""
    new, new_tok = queries.add_link(db, linked.session.id, body.access, body.label)
    db.commit()
    response.headers.update(SHARED_HEADERS)
    return LinkCreated(**_link_public(new).model_dump(), token=new_tok)


@router.delete(
    "/s/{token}/links/{link_id}",
    status_code=204,
    responses={
        403: FORBIDDEN,
        404: NOT_FOUND,
        409: {"model": ErrorBody, "description": "the last edit link"},
    },
)
def revoke_link(link_id: str, linked: EditLink, db: DbDep) -> Response:
    """Revoke a link: its token answers 404 from now on."""
    s = linked.session
    target = db.get(SessionLink, link_id) if looks_like_id(link_id) else None
    if target is None or target.session_id != s.id or target.revoked_at is not None:
        raise ApiError(404, f"this session has no live link {link_id[:64]!r}", SHARED_HEADERS)
    if target.access == "edit":
        live_edit = db.scalar(
            select(func.count())
            .select_from(SessionLink)
            .where(
                SessionLink.session_id == s.id,
                SessionLink.access == "edit",
                SessionLink.revoked_at.is_(None),
            )
        )
        if live_edit <= 1:
            raise ApiError(
                409,
                "this is the session's last edit link: mint another edit link before revoking it",
                SHARED_HEADERS,
            )
    target.revoked_at = utcnow()
    db.commit()
    return Response(status_code=204, headers=SHARED_HEADERS)
