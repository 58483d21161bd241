"""Migrations: a fresh database of either kind gets every table, twice is harmless, and
several processes starting at once do not trip over each other."""

from __future__ import annotations

import threading

import sqlalchemy as sa
from accmocap.storage.db import make_engine
from accmocap.storage.migrate import alembic_config, current_revision, upgrade
from accmocap.storage.models import Base
from alembic.script import ScriptDirectory
from sqlalchemy import inspect, text

# the newest migration (every branch that adds one moves it)
HEAD = ScriptDirectory.from_config(alembic_config()).get_current_head()
TABLES = {
    "workspaces",
    "recordings",
    "jobs",
    "uploads",
    "range_calibrations",
    "board_profiles",
    "boards",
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
    assert current_revision(db_url) == HEAD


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
    assert current_revision(db_url) == HEAD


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


def test_migrations_match_the_models(db_url):
    """Alembic's autogenerate finds nothing to add: the migrations make what models.py says."""
    from alembic.autogenerate import compare_metadata
    from alembic.runtime.migration import MigrationContext

    upgrade(db_url)
    engine = make_engine(db_url)
    try:
        with engine.connect() as conn:
            diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    finally:
        engine.dispose()
    assert diff == []


def test_rows_from_before_workspaces_go_into_one_workspace_whose_link_is_minted_once(
    db_url, tmp_path
):
    from accmocap.api.app import create_app
    from accmocap.settings import Settings
    from fastapi.testclient import TestClient

    upgrade(db_url, "0001")
    engine = make_engine(db_url)
    try:
        with engine.begin() as conn:
            conn.execute(
                text(
                    "INSERT INTO recordings (id, created_at, name, size_bytes, sample_rate_hz, "
                    "channels, audio_frames, audio_format, audio_subtype, duration_s, sensors) "
                    "VALUES ('" + "a" * 32 + "', CURRENT_TIMESTAMP, 'old take', 10, 48000, 2, 1, "
                    "'WAV', 'PCM_16', 1.0, '{}')"
                )
            )
            conn.execute(
                text(
                    "INSERT INTO sessions (id, created_at, updated_at, version, document) "
                    "VALUES ('" + "b" * 32 + "', CURRENT_TIMESTAMP, CURRENT_TIMESTAMP, 1, '{}')"
                )
            )
    finally:
        engine.dispose()
    settings = Settings(
        data_dir=tmp_path / "data",
        database_url=db_url,
        in_process_worker=False,
        allowed_hosts=["testserver"],
    )
    with TestClient(create_app(settings)) as client:
        link_file = settings.data_dir / "legacy-workspace-link.txt"
        assert oct(link_file.stat().st_mode & 0o777) == "0o600"
        token = link_file.read_text().split("/w/")[-1].strip()
        listed = client.get(f"/api/w/{token}/recordings").json()
        assert [r["name"] for r in listed["items"]] == ["old take"]
        assert client.get(f"/api/w/{token}").json()["usage"]["sessions"] == 1
        link_file.unlink()
    with TestClient(create_app(settings)):  # a second start mints nothing new
        assert not link_file.exists()


def test_stored_board_profiles_become_boards_of_the_same_id(db_url):
    """0004: a profile stored before boards existed is a board (same id, name, its profile)."""
    upgrade(db_url, "0003")
    engine = make_engine(db_url)
    ws, prof = "c" * 32, "d" * 32
    try:
        with engine.begin() as conn:
            conn.execute(
                text(
                    "INSERT INTO workspaces (id, created_at, name, kind) "
                    f"VALUES ('{ws}', CURRENT_TIMESTAMP, 'w', 'user')"
                )
            )
            profile = {
                "name": "mid",
                "supply_volts": 3.3,
                "reference_volts": 1.65,
                "sensor_volts_per_g": 0.3,
            }
            conn.execute(
                text(
                    "INSERT INTO board_profiles (id, workspace_id, created_at, name, profile) "
                    f"VALUES ('{prof}', '{ws}', CURRENT_TIMESTAMP, 'mid', :profile)"
                ).bindparams(sa.bindparam("profile", type_=sa.JSON)),
                {"profile": profile},
            )
        upgrade(db_url)
        with engine.connect() as conn:
            rows = conn.execute(text("SELECT id, workspace_id, name, profile_id FROM boards")).all()
            cols = {c["name"] for c in inspect(conn).get_columns("recordings")}
            sensors = conn.execute(text("SELECT sensors FROM boards")).scalar_one()
    finally:
        engine.dispose()
    assert [tuple(r) for r in rows] == [(prof, ws, "mid", prof)]
    assert sensors in ({}, "{}")
    assert "board_id" in cols
