"""Timestamped comments on a session, left by anyone holding a link.

A view link cannot PUT the document, so comments have their own routes:
``POST /api/s/{token}/comments`` (view or edit link) adds one at a time on the take's clock,
``DELETE /api/s/{token}/comments/{id}`` (edit link only) removes one. Comments live in the
session document (``comments``), but they are not part of the editors' versioned edits: adding
or deleting one does not move the ETag (an editor's autosave is never refused because a viewer
commented), and a PUT keeps the stored comments whatever its body says.
"""

from __future__ import annotations

from fastapi import APIRouter, Response
from sqlalchemy import select
from sqlalchemy.orm import Session

from accmocap.api.deps import SHARED_HEADERS, DbDep, EditLink, ReadViewLink, ViewLink
from accmocap.api.errors import ApiError
from accmocap.api.models import MAX_COMMENTS, CommentCreate, CommentList, ErrorBody
from accmocap.api.routes.sessions import FORBIDDEN, NOT_FOUND
from accmocap.session.document import Comment
from accmocap.session.migrate import read_stored
from accmocap.storage.models import SessionRow, new_id, utcnow

router = APIRouter(tags=["comments"])


def _locked_row(db: Session, session_id: str) -> SessionRow:
    # FOR UPDATE on PostgreSQL: two viewers commenting at once both land
    row = db.scalars(select(SessionRow).where(SessionRow.id == session_id).with_for_update()).one()
    return row


@router.get("/s/{token}/comments", response_model=CommentList, responses={404: NOT_FOUND})
def list_comments(linked: ReadViewLink, response: Response) -> CommentList:
    """The session's comments, by time on the take."""
    response.headers.update(SHARED_HEADERS)
    doc = read_stored(linked.session.document)
    return CommentList(items=sorted(doc.comments, key=lambda c: (c.t_s, c.created_at)))


@router.post(
    "/s/{token}/comments",
    status_code=201,
    response_model=Comment,
    responses={
        404: NOT_FOUND,
        409: {"model": ErrorBody, "description": "the session has too many comments"},
    },
)
def add_comment(body: CommentCreate, linked: ViewLink, db: DbDep, response: Response) -> Comment:
    """Leave a comment at a time on the take (view or edit link; the name is optional)."""
    row = _locked_row(db, linked.session.id)
    doc = read_stored(row.document)
    if len(doc.comments) >= MAX_COMMENTS:
        raise ApiError(
            409,
            f"this session already has {MAX_COMMENTS} comments: ask an editor to delete old ones",
            SHARED_HEADERS,
        )
    comment = Comment(
        id=new_id(),
        t_s=body.t_s,
        text=body.text.strip(),
        author=(body.author or "").strip() or None,
        created_at=utcnow(),
    )
    row.document = doc.model_copy(update={"comments": [*doc.comments, comment]}).model_dump(
        mode="json"
    )
    db.commit()
    response.headers.update(SHARED_HEADERS)
    return comment


@router.delete(
    "/s/{token}/comments/{comment_id}",
    status_code=204,
    responses={403: FORBIDDEN, 404: NOT_FOUND},
)
def delete_comment(comment_id: str, linked: EditLink, db: DbDep) -> Response:
    """Delete a comment (edit links only)."""
    row = _locked_row(db, linked.session.id)
    doc = read_stored(row.document)
    kept = [c for c in doc.comments if c.id != comment_id]
    if len(kept) == len(doc.comments):
        raise ApiError(404, f"this session has no comment {comment_id[:64]!r}", SHARED_HEADERS)
    row.document = doc.model_copy(update={"comments": kept}).model_dump(mode="json")
    db.commit()
    return Response(status_code=204, headers=SHARED_HEADERS)
