"""Boards and board profiles of a workspace (issue 12 item 1, issue 9 item 3).

A **board** (``/api/w/{workspace_token}/boards``) is what its owner picks on /capture, /upload
or a session: a name, the serials of its five sensors (positions s1..s5; their range
calibrations are found through the serials, ``/sensors``) and optionally the profile of its
build. A recording made with it (``board_id``) knows its serials from it, and the decode worker
decodes it with the board's profile. What a board learnt is kept on the server, so every
session and every browser of the workspace finds it again.

A **board profile** (``/api/w/{workspace_token}/board-profiles``, shared/boards) is the voltages
of one build: the decoder's evidence for the data polarity and for the start edge of a still
take. Profiles are never changed: a board given a new profile gets a new profile row.

A session's links reach the boards of the session's workspace too, so a shared session page
can choose one: a view link lists them (``/api/s/{token}/boards``), an edit link may add one or
change one (``/api/s/{token}/workspace/boards``, as its takes are changed through
``/api/s/{token}/workspace/recordings``), whoever's browser holds it.
"""

from __future__ import annotations

from collections.abc import Sequence

from fastapi import APIRouter, Response
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from accmocap.api import queries
from accmocap.api.deps import (
    SHARED_HEADERS,
    DbDep,
    EditLinkBoards,
    ReadDbDep,
    ReadViewLink,
    Workspace,
)
from accmocap.api.errors import ApiError
from accmocap.api.models import (
    BoardCreate,
    BoardList,
    BoardProfileList,
    BoardProfilePublic,
    BoardPublic,
    BoardSensor,
    BoardUpdate,
    ErrorBody,
    SensorMap,
)
from accmocap.board_profile import BoardProfile
from accmocap.storage.models import (
    Board,
    BoardProfileRow,
    Recording,
    looks_like_id,
    utcnow,
)

profile_router = APIRouter(prefix="/w/{workspace_token}/board-profiles", tags=["boards"])
router = APIRouter(prefix="/w/{workspace_token}/boards", tags=["boards"])
session_router = APIRouter(prefix="/s/{token}/boards", tags=["sessions"])
session_workspace_router = APIRouter(prefix="/s/{token}/workspace/boards", tags=["sessions"])
PROFILE_ERRORS = {
    404: {"model": ErrorBody, "description": "no such board profile"},
    422: {"model": ErrorBody, "description": "not a valid board profile"},
}
ERRORS = {
    404: {"model": ErrorBody, "description": "no such board (or board profile) here"},
    422: {"model": ErrorBody, "description": "bad input"},
}


# -- board profiles ------------------------------------------------------------------------
def _profile_public(row: BoardProfileRow) -> BoardProfilePublic:
    return BoardProfilePublic(
        id=row.id, created_at=row.created_at, profile=BoardProfile.model_validate(row.profile)
    )


def get_profile(db: Session, workspace_id: str, profile_id: str) -> BoardProfileRow:
    row = db.get(BoardProfileRow, profile_id) if looks_like_id(profile_id) else None
    if row is None or row.workspace_id != workspace_id:
        raise ApiError(
            404,
            f"no board profile {profile_id[:64]} in this workspace: POST one to its "
            "board-profiles, or give the profile itself",
        )
    return row


def _store_profile(db: Session, workspace_id: str, profile: BoardProfile) -> BoardProfileRow:
    row = BoardProfileRow(workspace_id=workspace_id, name=profile.name, profile=profile.to_dict())
    db.add(row)
    db.flush()
    return row


@profile_router.post(
    "", status_code=201, response_model=BoardProfilePublic, responses=PROFILE_ERRORS
)
def create_board_profile(body: BoardProfile, workspace: Workspace, db: DbDep) -> BoardProfilePublic:
    """Store a board profile (the JSON of shared/boards/board.schema.json)."""
    row = _store_profile(db, workspace.id, body)
    db.commit()
    return _profile_public(row)


@profile_router.get("", response_model=BoardProfileList)
def list_board_profiles(workspace: Workspace, db: ReadDbDep) -> BoardProfileList:
    """The workspace's board profiles, newest first."""
    rows = db.scalars(
        select(BoardProfileRow)
        .where(BoardProfileRow.workspace_id == workspace.id)
        .order_by(BoardProfileRow.created_at.desc())
    ).all()
    return BoardProfileList(items=[_profile_public(r) for r in rows])


@profile_router.get("/{profile_id}", response_model=BoardProfilePublic, responses=PROFILE_ERRORS)
def read_board_profile(profile_id: str, workspace: Workspace, db: ReadDbDep) -> BoardProfilePublic:
    """One stored board profile of the workspace."""
    return _profile_public(get_profile(db, workspace.id, profile_id))


# -- boards --------------------------------------------------------------------------------
def board_public(db: Session, board: Board) -> BoardPublic:
    return board_publics(db, [board])[0]


def board_publics(db: Session, boards: Sequence[Board]) -> list[BoardPublic]:
    """The boards as the API shows them, with three queries for any number of boards (their
    sensors' newest calibrations, their profiles, their recordings counted), not one each."""
    if not boards:
        return []
    maps = {b.id: SensorMap(**(b.sensors or {})) for b in boards}
    serials = {getattr(m, pos) for m in maps.values() for pos in queries.SENSOR_POSITIONS} - {None}
    workspaces = {b.workspace_id for b in boards}
    cals = {
        (ws, serial): cal
        for ws in workspaces  # one workspace's boards in practice: one query
        for serial, cal in queries.latest_calibrations(db, ws, serials).items()
    }
    profile_ids = {b.profile_id for b in boards if b.profile_id}
    profiles = (
        {
            p.id: p
            for p in db.scalars(select(BoardProfileRow).where(BoardProfileRow.id.in_(profile_ids)))
        }
        if profile_ids
        else {}
    )
    used = dict(
        db.execute(
            select(Recording.board_id, func.count(Recording.id))
            .where(Recording.board_id.in_([b.id for b in boards]))
            .group_by(Recording.board_id)
        ).all()
    )
    out = []
    for board in boards:
        sensors = maps[board.id]
        positions = []
        for pos in queries.SENSOR_POSITIONS:
            serial = getattr(sensors, pos)
            cal = cals.get((board.workspace_id, serial)) if serial else None
            positions.append(
                BoardSensor(
                    position=pos,
                    serial=serial,
                    range_calibration_id=cal.id if cal else None,
                    calibrated_at=cal.created_at if cal else None,
                )
            )
        prof = profiles.get(board.profile_id) if board.profile_id else None
        out.append(
            BoardPublic(
                id=board.id,
                name=board.name,
                created_at=board.created_at,
                updated_at=board.updated_at,
                sensors=sensors,
                profile_id=prof.id if prof else None,
                profile=BoardProfile.model_validate(prof.profile) if prof else None,
                positions=positions,
                recordings=used.get(board.id, 0),
            )
        )
    return out


def _boards(db: Session, workspace_id: str) -> BoardList:
    rows = db.scalars(
        select(Board)
        .where(Board.workspace_id == workspace_id)
        .order_by(Board.name, Board.created_at, Board.id)
    ).all()
    return BoardList(items=board_publics(db, rows))


def _profile_for(
    db: Session, workspace_id: str, profile: BoardProfile | None, profile_id: str | None
) -> str | None:
    if profile is not None and profile_id is not None:
        raise ApiError(422, "give either profile or profile_id, not both")
    if profile is not None:
        return _store_profile(db, workspace_id, profile).id
    if profile_id is not None:
        return get_profile(db, workspace_id, profile_id).id
    return None


def create_board_in(db: Session, workspace_id: str, body: BoardCreate) -> Board:
    board = Board(
        workspace_id=workspace_id,
        name=body.name,
        sensors=body.sensors.model_dump(),
        profile_id=_profile_for(db, workspace_id, body.profile, body.profile_id),
    )
    db.add(board)
    db.commit()
    return board


@router.post("", status_code=201, response_model=BoardPublic, responses=ERRORS)
def create_board(
    workspace_token: str, body: BoardCreate, workspace: Workspace, db: DbDep, response: Response
) -> BoardPublic:
    """A new board: its name, its sensors' serials and optionally its profile."""
    board = create_board_in(db, workspace.id, body)
    response.headers["Location"] = f"/api/w/{workspace_token}/boards/{board.id}"
    return board_public(db, board)


@router.get("", response_model=BoardList)
def list_boards(workspace: Workspace, db: ReadDbDep) -> BoardList:
    """The workspace's boards, by name, each with its serials, profile and range calibrations."""
    return _boards(db, workspace.id)


@router.get("/{board_id}", response_model=BoardPublic, responses=ERRORS)
def read_board(board_id: str, workspace: Workspace, db: ReadDbDep) -> BoardPublic:
    """One board of the workspace."""
    return board_public(db, queries.board_in(db, workspace.id, board_id))


def update_board_in(db: Session, workspace_id: str, board_id: str, body: BoardUpdate) -> Board:
    """The fields given changed (one of the workspace's boards, else 404); committed."""
    board = queries.board_in(db, workspace_id, board_id)
    given = body.model_fields_set
    if "name" in given:
        if body.name is None:
            raise ApiError(422, "name: a board needs a name")
        board.name = body.name
    if "sensors" in given:
        board.sensors = (body.sensors or SensorMap()).model_dump()
    if "profile" in given or "profile_id" in given:
        before = board.profile_id
        board.profile_id = _profile_for(db, workspace_id, body.profile, body.profile_id)
        # its recordings decoded (or refused) with the old profile are decoded with the new one
        # (or without, when it was taken off): their status says so meanwhile
        recs = db.scalars(select(Recording).where(Recording.board_id == board.id)).all()
        queries.redecode_all_for_profile(db, recs, before, board.profile_id)  # one query
    board.updated_at = utcnow()
    db.commit()
    return board


@router.patch("/{board_id}", response_model=BoardPublic, responses=ERRORS)
def update_board(board_id: str, body: BoardUpdate, workspace: Workspace, db: DbDep) -> BoardPublic:
    """Rename a board, change its serials or its profile (the fields given). A new profile, or
    none, decodes its recordings again where they came from the old one."""
    return board_public(db, update_board_in(db, workspace.id, board_id, body))


@router.delete("/{board_id}", status_code=204, responses=ERRORS)
def delete_board(board_id: str, workspace: Workspace, db: DbDep) -> Response:
    """Delete a board. Its recordings keep the serials they had from it (written into their
    own sensor maps) and its profile stays stored; they just no longer name a board."""
    board = queries.board_in(db, workspace.id, board_id)
    for rec in db.scalars(select(Recording).where(Recording.board_id == board.id)).all():
        rec.sensors = queries.merged_sensors(rec.sensors, board)
        rec.board_id = None
    db.delete(board)
    db.commit()
    return Response(status_code=204)


# -- a session's view: the boards of its workspace -----------------------------------------
@session_router.get("", response_model=BoardList, responses={404: ERRORS[404]})
def list_session_boards(linked: ReadViewLink, db: ReadDbDep, response: Response) -> BoardList:
    """The boards of the session's workspace (to choose the session's board)."""
    response.headers.update(SHARED_HEADERS)
    return _boards(db, linked.session.workspace_id)


# -- through a session's edit link: the boards of the session's workspace, made or changed --
EDIT_LINK_ERRORS = {
    403: {"model": ErrorBody, "description": "a view link cannot add or change boards"},
    404: {"model": ErrorBody, "description": "an unknown or revoked link, or no such board here"},
    422: ERRORS[422],
}


@session_workspace_router.post(
    "", status_code=201, response_model=BoardPublic, responses=EDIT_LINK_ERRORS
)
def create_session_workspace_board(
    body: BoardCreate, workspace: EditLinkBoards, db: DbDep, response: Response
) -> BoardPublic:
    """Through a session's edit link: a new board in the session's workspace (the session
    page's "New board…", whoever's browser holds the link; a view link is 403)."""
    response.headers.update(SHARED_HEADERS)
    return board_public(db, create_board_in(db, workspace.id, body))


@session_workspace_router.patch(
    "/{board_id}", response_model=BoardPublic, responses=EDIT_LINK_ERRORS
)
def update_session_workspace_board(
    board_id: str, body: BoardUpdate, workspace: EditLinkBoards, db: DbDep, response: Response
) -> BoardPublic:
    """Through a session's edit link: change one of the session's workspace's boards, as the
    workspace's own PATCH does (another workspace's board is 404; a view link is 403)."""
    response.headers.update(SHARED_HEADERS)
    return board_public(db, update_board_in(db, workspace.id, board_id, body))
