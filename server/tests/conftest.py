"""Shared fixtures: a real PostgreSQL server (session-wide), databases over [sqlite,
postgresql], the app through httpx, live servers in subprocesses, and WAV makers."""

from __future__ import annotations

import glob
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import httpx
import numpy as np
import pytest
import soundfile as sf

REPO = Path(__file__).resolve().parents[2]
ACCMOCAP = [sys.executable, "-m", "accmocap.cli"]


# -- PostgreSQL ----------------------------------------------------------------------------
def _pg_bindir() -> Path | None:
    found = shutil.which("initdb")
    if found and shutil.which("pg_ctl"):
        return Path(found).resolve().parent
    for d in sorted(glob.glob("/usr/lib/postgresql/*/bin"), reverse=True):
        if os.path.exists(os.path.join(d, "initdb")):
            return Path(d)
    return None


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class PgServer:
    host: str
    port: int
    user: str

    def url(self, dbname: str = "postgres") -> str:
        return f"postgresql+psycopg://{self.user}@{self.host}:{self.port}/{dbname}"

    def admin(self):
        import psycopg

        return psycopg.connect(
            host=self.host, port=self.port, user=self.user, dbname="postgres", autocommit=True
        )


@pytest.fixture(scope="session")
def postgres_server():
    """A throw-away PostgreSQL cluster on a free loopback port, as the `postgres` user."""
    bindir = _pg_bindir()
    if bindir is None:
        if os.environ.get("CI") == "true":
            pytest.fail("PostgreSQL (initdb, pg_ctl) is not installed, and CI=true needs it")
        pytest.skip("PostgreSQL is not installed (apt-get install postgresql): skipping its runs")
    base = Path(tempfile.mkdtemp(prefix="accmocap-pg-"))
    data, sock, logfile = base / "data", base / "sock", base / "server.log"
    sock.mkdir()
    as_root = os.geteuid() == 0

    def run_pg(*cmd: str) -> None:
        full = [str(bindir / cmd[0]), *cmd[1:]]
        if as_root:
            full = ["runuser", "-u", "postgres", "--", *full]
        subprocess.run(full, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    os.chmod(base, 0o755)
    if as_root:
        for p in (base, sock):
            shutil.chown(p, "postgres", "postgres")
    user = "postgres" if as_root else os.environ.get("USER", "postgres")
    run_pg("initdb", "-D", str(data), "-A", "trust", "-U", user, "--no-sync", "-E", "UTF8")
    port = free_port()
    opts = (
        f"-p {port} -k {sock} -c listen_addresses=127.0.0.1 -c fsync=off "
        "-c synchronous_commit=off -c full_page_writes=off -c max_connections=200"
    )
    run_pg("pg_ctl", "-D", str(data), "-o", opts, "-l", str(logfile), "-w", "-t", "60", "start")
    try:
        yield PgServer("127.0.0.1", port, user)
    finally:
        try:
            run_pg("pg_ctl", "-D", str(data), "-m", "immediate", "-w", "stop")
        finally:
            shutil.rmtree(base, ignore_errors=True)


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path):
    """A fresh, empty database URL on each backend."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'test.sqlite3'}"
        return
    pg: PgServer = request.getfixturevalue("postgres_server")
    name = f"t_{uuid.uuid4().hex[:16]}"
    with pg.admin() as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    yield pg.url(name)
    with pg.admin() as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


# -- the app -------------------------------------------------------------------------------
@pytest.fixture
def settings(tmp_path, db_url):
    from accmocap.settings import Settings

    return Settings(
        data_dir=tmp_path / "data",
        database_url=db_url,
        in_process_worker=False,
        worker_poll_s=0.05,
        events_poll_s=0.05,
        job_heartbeat_s=0.2,
        allowed_hosts=["testserver", "127.0.0.1", "localhost"],
    )


@pytest.fixture
def client(settings):
    from accmocap.api.app import create_app
    from fastapi.testclient import TestClient

    with TestClient(create_app(settings)) as c:
        yield c


class WorkspaceClient:
    """Requests into one workspace: a path such as ``/recordings`` goes to
    ``/api/w/<token>/recordings``; a full ``/api/...`` path (a Location header) goes as it is."""

    def __init__(self, http, token: str) -> None:
        self.http = http
        self.token = token
        self.prefix = f"/api/w/{token}"

    def url(self, path: str) -> str:
        return path if path.startswith(("/api/", "http")) else self.prefix + path

    def request(self, method: str, path: str, **kwargs):
        return self.http.request(method, self.url(path), **kwargs)

    def get(self, path: str, **kw):
        return self.request("GET", path, **kw)

    def post(self, path: str, **kw):
        return self.request("POST", path, **kw)

    def put(self, path: str, **kw):
        return self.request("PUT", path, **kw)

    def patch(self, path: str, **kw):
        return self.request("PATCH", path, **kw)

    def delete(self, path: str, **kw):
        return self.request("DELETE", path, **kw)

    def head(self, path: str, **kw):
        return self.request("HEAD", path, **kw)

    def options(self, path: str, **kw):
        return self.request("OPTIONS", path, **kw)

    def stream(self, method: str, path: str, **kw):
        return self.http.stream(method, self.url(path), **kw)


def new_workspace(http, name: str = "") -> WorkspaceClient:
    """A fresh workspace on ``http`` (a TestClient or an httpx.Client of a live server)."""
    r = http.post("/api/workspaces", json={"name": name})
    assert r.status_code == 201, r.text
    return WorkspaceClient(http, r.json()["token"])


@pytest.fixture
def ws(client) -> WorkspaceClient:
    """A workspace of the test app, as a client of its routes."""
    return new_workspace(client)


@pytest.fixture
def worker(client):
    """A decode worker on the client's database and blobs (run its jobs with run_once)."""
    from accmocap.jobs.worker import Worker

    state = client.app.state
    return Worker(state.settings, state.sessions, state.blobs, worker_id="test-worker")


# -- live servers in subprocesses ------------------------------------------------------------
@dataclass
class LiveProcess:
    proc: subprocess.Popen
    log_path: Path
    url: str = ""

    def stop(self, sig: int = signal.SIGTERM, timeout_s: float = 15.0) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)

    def log(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""


def _env(data_dir: Path, db_url: str | None, extra: dict[str, str] | None) -> dict[str, str]:
    env = {**os.environ, "ACCMOCAP_DATA_DIR": str(data_dir), "PYTHONUNBUFFERED": "1"}
    env.pop("DATABASE_URL", None)
    if db_url:
        env["DATABASE_URL"] = db_url
    env.update(extra or {})
    return env


@pytest.fixture
def start_server(tmp_path):
    """start_server(data_dir, db_url=None, worker=True, env={}) -> LiveProcess (stopped after)."""
    started: list[LiveProcess] = []

    def _start(
        data_dir: Path,
        db_url: str | None = None,
        worker: bool = True,
        env: dict[str, str] | None = None,
    ) -> LiveProcess:
        port = free_port()
        log_path = tmp_path / f"server-{port}.log"
        cmd = [
            *ACCMOCAP,
            "serve",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--data",
            str(data_dir),
        ]
        if not worker:
            cmd.append("--no-worker")
        with open(log_path, "wb") as log:
            proc = subprocess.Popen(
                cmd, env=_env(data_dir, db_url, env), stdout=log, stderr=subprocess.STDOUT
            )
        live = LiveProcess(proc, log_path, f"http://127.0.0.1:{port}")
        started.append(live)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if proc.poll() is not None:
                raise RuntimeError(f"server exited early:\n{live.log()}")
            try:
                if httpx.get(live.url + "/api/health", timeout=1).status_code == 200:
                    return live
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        raise RuntimeError(f"server did not answer /api/health:\n{live.log()}")

    yield _start
    for live in started:
        live.stop()


@pytest.fixture
def start_worker(tmp_path):
    """start_worker(data_dir, db_url=None, env={}) -> LiveProcess (`accmocap worker`)."""
    started: list[LiveProcess] = []

    def _start(
        data_dir: Path, db_url: str | None = None, env: dict[str, str] | None = None
    ) -> LiveProcess:
        log_path = tmp_path / f"worker-{len(started)}.log"
        with open(log_path, "wb") as log:
            proc = subprocess.Popen(
                [*ACCMOCAP, "worker", "--data", str(data_dir)],
                env=_env(data_dir, db_url, env),
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        live = LiveProcess(proc, log_path)
        started.append(live)
        return live

    yield _start
    for live in started:
        live.stop()


# -- recordings ------------------------------------------------------------------------------
def write_stereo_wav(
    path: Path,
    seconds: float = 1.0,
    rate: int = 48000,
    subtype: str = "PCM_16",
    channels: int = 2,
    seed: int = 0,
) -> Path:
    """A valid WAV of noise (headers right, no board signal in it)."""
    rng = np.random.default_rng(seed)
    data = (rng.standard_normal((int(seconds * rate), channels)) * 0.1).astype(np.float32)
    sf.write(str(path), data if channels > 1 else data[:, 0], rate, subtype=subtype)
    return path


def simulate_wav(path: Path, **kwargs) -> Path:
    """A realistic board recording from the simulator (accmocap.sim)."""
    from accmocap.sim import simulate_to_wav

    simulate_to_wav(str(path), **kwargs)
    return path


@pytest.fixture(scope="session")
def board_wav(tmp_path_factory) -> Path:
    """A short simulated recording (ideal card, static pose) that decodes."""
    path = tmp_path_factory.mktemp("wavs") / "board.wav"
    return simulate_wav(path, motion="static", profile="ideal", duration_s=3.0, seed=1)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def stereo_wav():
    """stereo_wav(path, seconds=1.0, rate=48000, subtype="PCM_16", channels=2) -> path."""
    return write_stereo_wav


@pytest.fixture(scope="session")
def simulated_wav():
    """simulated_wav(path, motion=..., profile=..., duration_s=..., seed=...) -> path."""
    return simulate_wav
