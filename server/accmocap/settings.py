"""The server's settings: one pydantic-settings class, read from the environment.

Every variable is ``ACCMOCAP_<FIELD>`` (``ACCMOCAP_DATA_DIR``, ``ACCMOCAP_MAX_UPLOAD_BYTES``...),
except the database, which also answers to the conventional ``DATABASE_URL``.
Command-line flags (``accmocap serve --data DIR``) override the environment.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import AliasChoices, Field
from pydantic_settings import BaseSettings, SettingsConfigDict

GIB = 1024**3


def _default_web_dist() -> Path:
    # The repository's web/dist when running from a checkout; else ./web/dist.
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "web" / "package.json").is_file():
            return parent / "web" / "dist"
    return Path("web/dist").resolve()


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="ACCMOCAP_", extra="ignore")

    data_dir: Path = Path("./data")  # the database (SQLite) and the blobs live here
    database_url: str | None = Field(
        default=None, validation_alias=AliasChoices("DATABASE_URL", "ACCMOCAP_DATABASE_URL")
    )  # None: SQLite in WAL mode at <data_dir>/accmocap.sqlite3
    max_upload_bytes: int = 2 * GIB  # bytes; larger uploads are answered 413
    upload_chunk_bytes: int = 1024 * 1024  # bytes written per disk write while streaming
    job_lease_s: float = 30.0  # seconds a claimed job stays a worker's without a heartbeat
    job_heartbeat_s: float = 2.0  # seconds between a worker's heartbeats (progress + lease)
    job_max_attempts: int = 3  # claims of one job before it is failed for good
    worker_poll_s: float = 0.5  # seconds an idle worker waits before looking for a job again
    upload_expire_s: float = 7 * 24 * 3600.0  # seconds an unfinished upload is kept idle
    failed_upload_expire_s: float = 24 * 3600.0  # seconds a failed upload's record is kept
    cleanup_every_s: float = 600.0  # seconds between a worker's clean-ups
    worker_alive_file: Path | None = None  # touched by every worker loop (container health)
    in_process_worker: bool = True  # `accmocap serve` runs a decode worker thread itself
    events_poll_s: float = 0.5  # seconds between database reads of a server-sent event stream
    events_keepalive_s: float = 15.0  # seconds between SSE comments that keep proxies open
    migrate_on_start: bool = True  # apply Alembic migrations when the app or a worker starts
    web_dist: Path = Field(default_factory=_default_web_dist)  # the built web app (Vite)
    upload_commit_bytes: int = 4 * 1024 * 1024  # bytes between a tus PATCH's fsync + commit
    max_json_bytes: int = 5 * 1024 * 1024  # bytes of any request body that is not an upload
    max_event_streams: int = 256  # progress streams one API process serves at once
    # Host names the server answers to (a DNS-rebinding page uses another): loopback by
    # default; add the LAN name or address (ACCMOCAP_ALLOWED_HOSTS='["studio.lan"]'), or "*"
    allowed_hosts: list[str] = ["127.0.0.1", "localhost", "::1", "[::1]"]
    header_timeout_s: float = 10.0  # seconds a client has to send a request's headers
    body_timeout_s: float = 60.0  # seconds a request body may pause before it is cut
    keepalive_timeout_s: float = 5.0  # seconds an idle keep-alive connection stays open
    limit_concurrency: int = 2000  # connections + tasks before new ones are answered 503
    max_workspaces: int = 10_000
    workspace_max_recordings: int = 10_000  # recordings + unfinished uploads
    workspace_max_bytes: int = 200 * GIB  # bytes of audio
    workspace_max_sessions: int = 10_000
    workspace_max_open_uploads: int = 32  # unfinished tus uploads at once
    min_free_disk_bytes: int = 256 * 1024 * 1024  # new data is refused below this much free
    orphan_blob_age_s: float = 3600.0  # seconds before a blob no row names is swept

    @property
    def sqlalchemy_url(self) -> str:
        """The URL for SQLAlchemy; plain postgres:// URLs are sent to psycopg 3."""
        url = self.database_url
        if not url:
            return f"sqlite:///{(self.data_dir / 'accmocap.sqlite3').resolve()}"
        for prefix in ("postgres://", "postgresql://"):
            if url.startswith(prefix):
                return "postgresql+psycopg://" + url[len(prefix) :]
        return url

    @property
    def blob_dir(self) -> Path:
        return self.data_dir / "blobs"
