"""`accmocap serve` refuses what it cannot do in one line; settings come from the
environment (DATABASE_URL, ACCMOCAP_*) with the embedded SQLite default."""

from __future__ import annotations

import socket
import subprocess
import sys

from accmocap.settings import Settings


def test_port_in_use_is_one_line_and_exit_2(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        out = subprocess.run(
            [
                sys.executable,
                "-m",
                "accmocap.cli",
                "serve",
                "--port",
                str(port),
                "--data",
                str(tmp_path),
            ],
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and f"cannot listen on 127.0.0.1:{port}" in lines[0]


def test_a_data_folder_that_cannot_be_made_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "a file").write_text("not a folder")
    data = tmp_path / "a file" / "data"
    with socket.socket() as free:
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    out = subprocess.run(
        [sys.executable, "-m", "accmocap.cli", "serve", "--port", str(port), "--data", str(data)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert f"cannot use {data} as the data folder" in lines[0] and "--data" in lines[0]


def test_settings_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("ACCMOCAP_DATA_DIR", str(tmp_path))
    monkeypatch.setenv("ACCMOCAP_MAX_UPLOAD_BYTES", "12345")
    monkeypatch.delenv("DATABASE_URL", raising=False)
    s = Settings()
    assert s.data_dir == tmp_path and s.max_upload_bytes == 12345
    assert s.sqlalchemy_url == f"sqlite:///{tmp_path.resolve() / 'accmocap.sqlite3'}"
    monkeypatch.setenv("DATABASE_URL", "postgres://u:p@db:5432/accmocap")
    assert Settings().sqlalchemy_url == "postgresql+psycopg://u:p@db:5432/accmocap"
    assert Settings(data_dir=tmp_path / "cli").data_dir == tmp_path / "cli"  # flags win


def test_defaults_match_the_issue():
    s = Settings(_env_file=None)
    assert s.max_upload_bytes == 2 * 1024**3 and s.in_process_worker and s.migrate_on_start
