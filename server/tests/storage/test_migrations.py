"""Migrations: a fresh database of either kind gets every table, twice is harmless, and
several processes starting at once do not trip over each other."""

from __future__ import annotations

import threading

from accmocap.storage.db import make_engine
from accmocap.storage.migrate import current_revision, upgrade
from accmocap.storage.models import Base
from sqlalchemy import inspect, text

TABLES = {
    "recordings",
    "jobs",
    "uploads",
    "range_calibrations",
    "board_profiles",
    "sessions",
    "session_links",
}


def test_upgrade_creates_every_table_and_is_idempotent(db_url):
    upgrade(db_url)
    upgrade(db_url)
    engine = make_engine(db_url)
    try:
        names = set(inspect(engine).get_table_names())
    finally:
        engine.dispose()
    assert TABLES <= names
    assert TABLES == set(Base.metadata.tables)
    assert current_revision(db_url) == "0002"


def test_concurrent_starters_migrate_once(db_url):
    errors: list[BaseException] = []

    def start() -> None:
        try:
            upgrade(db_url)
        except BaseException as exc:  # noqa: BLE001 - collected for the assertion
            errors.append(exc)

    threads = [threading.Thread(target=start) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert current_revision(db_url) == "0002"


def test_sqlite_runs_in_wal_mode(tmp_path):
    url = f"sqlite:///{tmp_path / 'wal.sqlite3'}"
    upgrade(url)
    engine = make_engine(url)
    try:
        with engine.connect() as conn:
            assert conn.execute(text("PRAGMA journal_mode")).scalar() == "wal"
            assert conn.execute(text("PRAGMA foreign_keys")).scalar() == 1
    finally:
        engine.dispose()
