"""Dependencies as Annotated aliases (the template's deps.py)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.orm import Session, sessionmaker

from accmocap.settings import Settings
from accmocap.storage.blobs import LocalBlobStore


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_sessions(request: Request) -> sessionmaker[Session]:
    return request.app.state.sessions


def get_db(request: Request) -> Iterator[Session]:
    with request.app.state.sessions() as db:
        yield db


def get_blobs(request: Request) -> LocalBlobStore:
    return request.app.state.blobs


SettingsDep = Annotated[Settings, Depends(get_settings)]
SessionsDep = Annotated[sessionmaker[Session], Depends(get_sessions)]
# scope="function": the session (and on SQLite its write lock) ends when the route returns,
# before a file or a stream is sent.
DbDep = Annotated[Session, Depends(get_db, scope="function")]
BlobsDep = Annotated[LocalBlobStore, Depends(get_blobs)]
