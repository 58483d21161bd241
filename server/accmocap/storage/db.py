"""Engines and sessions: SQLite in WAL mode by default, PostgreSQL through DATABASE_URL."""

from __future__ import annotations

from typing import Any

from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy.orm import Session, sessionmaker

SQLITE_BUSY_TIMEOUT_MS = 30_000  # ms a writer waits for SQLite's single write lock
READ_ONLY = "accmocap_read_only"  # an execution option: this connection only reads


def is_sqlite(engine: Engine) -> bool:
    return engine.dialect.name == "sqlite"


def make_engine(url: str, *, immediate: bool = True) -> Engine:
    """An engine for ``url``.

    SQLite: WAL, foreign keys on, a long busy timeout, and transactions begun by us (pysqlite's
    own BEGIN handling is unreliable) with ``BEGIN IMMEDIATE``: a transaction that reads and
    then writes (a session PUT, a job claim, a migration) takes the write lock first, so two of
    them queue behind each other instead of one failing at once with "database is locked"
    (SQLite cannot upgrade a read snapshot that another writer has moved past). Sessions are
    short (the API closes them before a response streams), so the queue stays short.
    """
    if url.startswith("sqlite"):
        engine = create_engine(
            url,
            connect_args={"check_same_thread": False, "timeout": SQLITE_BUSY_TIMEOUT_MS / 1000},
        )

        @event.listens_for(engine, "connect")
        def _on_connect(dbapi_conn: Any, _record: Any) -> None:
            dbapi_conn.isolation_level = None  # we emit BEGIN ourselves, below
            cur = dbapi_conn.cursor()
            cur.execute("PRAGMA journal_mode=WAL")
            cur.execute("PRAGMA synchronous=NORMAL")
            cur.execute("PRAGMA foreign_keys=ON")
            cur.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
            cur.close()

        @event.listens_for(engine, "begin")
        def _on_begin(conn: Connection) -> None:
            read_only = conn.get_execution_options().get(READ_ONLY, False)
            conn.exec_driver_sql("BEGIN IMMEDIATE" if immediate and not read_only else "BEGIN")

        return engine
    return create_engine(url, pool_pre_ping=True, pool_size=10, max_overflow=20)


def make_sessionmaker(engine: Engine) -> sessionmaker[Session]:
    return sessionmaker(engine, expire_on_commit=False)


def make_read_sessionmaker(engine: Engine) -> sessionmaker[Session]:
    """Sessions for reads: on SQLite a plain (deferred) BEGIN, so a read takes no write lock
    and never waits behind a writer (WAL: readers see the last commit); the same as
    make_sessionmaker on PostgreSQL."""
    return sessionmaker(engine.execution_options(**{READ_ONLY: True}), expire_on_commit=False)
