"""Board profiles (shared/boards, issue 9): the voltages of a build, stored beside the range
calibrations of its sensors, for the decoder to tell the data polarity and the start edge of a
still take. Optional: every recording decodes without one. They belong to a workspace
(``/api/w/{workspace_token}/boards``), as range calibrations do."""

from __future__ import annotations

from fastapi import APIRouter
from sqlalchemy import select
from sqlalchemy.orm import Session

from accmocap.api.deps import DbDep, ReadDbDep, Workspace
from accmocap.api.errors import ApiError
from accmocap.api.models import BoardProfileList, BoardProfilePublic, ErrorBody
from accmocap.board_profile import BoardProfile
from accmocap.storage.models import BoardProfileRow, looks_like_id

router = APIRouter(prefix="/w/{workspace_token}/boards", tags=["boards"])
ERRORS = {
    404: {"model": ErrorBody, "description": "no such board profile"},
    422: {"model": ErrorBody, "description": "not a valid board profile"},
}


def _public(row: BoardProfileRow) -> BoardProfilePublic:
    return BoardProfilePublic(
        id=row.id, created_at=row.created_at, profile=BoardProfile.model_validate(row.profile)
    )


def get_board(db: Session, workspace_id: str, board_id: str) -> BoardProfileRow:
    row = db.get(BoardProfileRow, board_id) if looks_like_id(board_id) else None
    if row is None or row.workspace_id != workspace_id:
        raise ApiError(
            404, f"no board profile {board_id} in this workspace: POST one to its boards"
        )
    return row


@router.post("", status_code=201, response_model=BoardProfilePublic, responses=ERRORS)
def create_board(body: BoardProfile, workspace: Workspace, db: DbDep) -> BoardProfilePublic:
    """Store a board profile (the JSON of shared/boards/board.schema.json)."""
    row = BoardProfileRow(workspace_id=workspace.id, name=body.name, profile=body.to_dict())
    db.add(row)
    db.commit()
    return _public(row)


@router.get("", response_model=BoardProfileList)
def list_boards(workspace: Workspace, db: ReadDbDep) -> BoardProfileList:
    """The workspace's board profiles, newest first."""
    rows = db.scalars(
        select(BoardProfileRow)
        .where(BoardProfileRow.workspace_id == workspace.id)
        .order_by(BoardProfileRow.created_at.desc())
    ).all()
    return BoardProfileList(items=[_public(r) for r in rows])


@router.get("/{board_id}", response_model=BoardProfilePublic, responses=ERRORS)
def read_board(board_id: str, workspace: Workspace, db: ReadDbDep) -> BoardProfilePublic:
    """One stored board profile of the workspace."""
    return _public(get_board(db, workspace.id, board_id))
