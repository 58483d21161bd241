"""The FastAPI application: the API under /api, the web app at /.

``create_app(settings)`` builds it; its lifespan applies migrations, opens the database and
the blob store, and (by default) starts the in-process decode worker.
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from functools import partial
from typing import Any

from fastapi import APIRouter, FastAPI

from accmocap import __version__
from accmocap.api import errors, log_redact, queries
from accmocap.api.events import EventHub
from accmocap.api.limits import RequestLimits
from accmocap.api.method_override import TusMethodOverride
from accmocap.api.routes import (
    boards,
    clips,
    comments,
    demo,
    exports,
    health,
    recordings,
    sensors,
    sessions,
    uploads,
    web,
    workspaces,
)
from accmocap.jobs.cleanup import sweep_on_start
from accmocap.settings import Settings
from accmocap.storage.blobs import LocalBlobStore
from accmocap.storage.db import make_engine, make_read_sessionmaker, make_sessionmaker
from accmocap.storage.migrate import upgrade

log = logging.getLogger("accmocap.api")

api_router = APIRouter(prefix="/api")
api_router.include_router(health.router)
api_router.include_router(workspaces.router)
api_router.include_router(recordings.router)
api_router.include_router(uploads.router)
api_router.include_router(uploads.session_router)
api_router.include_router(sensors.router)
api_router.include_router(boards.router)
api_router.include_router(boards.profile_router)
api_router.include_router(sessions.router)
api_router.include_router(comments.router)
api_router.include_router(recordings.session_router)
api_router.include_router(recordings.session_workspace_router)
api_router.include_router(sensors.session_router)
api_router.include_router(boards.session_router)
api_router.include_router(boards.session_workspace_router)
api_router.include_router(demo.router)
api_router.include_router(exports.router)
api_router.include_router(clips.router)

# The app's own pages: scripts, styles and connections from this origin only (the viewport's
# textures and workers may be blob: URLs), never framed (clickjacking), no plugins. The API's
# own /api/docs page loads Swagger UI from a CDN, so it is left out of script-src 'self'.
CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; media-src 'self' blob:; connect-src 'self'; "
    "worker-src 'self' blob:; font-src 'self' data:; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'"
)
DOCS_CSP = "frame-ancestors 'none'; object-src 'none'; base-uri 'none'"


class SecurityHeaders:
    """Pure ASGI (request bodies stream through untouched). Share links are capabilities:
    ``Referrer-Policy: no-referrer`` keeps them from leaking to other sites; the CSP keeps
    other sites' scripts out and the app out of their frames."""

    HEADERS = (
        (b"referrer-policy", b"no-referrer"),
        (b"x-content-type-options", b"nosniff"),
        (b"x-frame-options", b"DENY"),
    )

    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        csp = DOCS_CSP if scope["path"].startswith("/api/docs") else CSP

        async def send_with_headers(message: Any) -> None:
            if message["type"] == "http.response.start":
                present = {k.lower() for k, _ in message.get("headers", [])}
                wanted = (*self.HEADERS, (b"content-security-policy", csp.encode()))
                extra = [(k, v) for k, v in wanted if k not in present]
                message = {**message, "headers": [*message.get("headers", []), *extra]}
            await send(message)

        await self.app(scope, receive, send_with_headers)


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    log_redact.install()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        if settings.migrate_on_start:
            upgrade(settings.sqlalchemy_url)
        engine = make_engine(settings.sqlalchemy_url)
        app.state.engine = engine
        app.state.sessions = make_sessionmaker(engine)
        app.state.read_sessions = make_read_sessionmaker(engine)
        app.state.events = EventHub(
            partial(recordings.read_job_event, app.state.read_sessions),
            settings.events_poll_s,
            settings.max_event_streams,
        )
        app.state.blobs = LocalBlobStore(settings.blob_dir)
        with app.state.sessions() as db:
            legacy = queries.claim_legacy_workspace(db, settings)
        if legacy:
            log.warning(
                "the recordings from before workspaces are in one workspace now; "
                "its link is in %s (open it in the browser, share it, delete the file)",
                legacy,
            )
        # what a killed server left (a raw upload cut mid-body, a decode's temporary frames)
        sweep_on_start(app.state.sessions, app.state.blobs, settings.orphan_blob_age_s)
        worker = None
        if settings.in_process_worker:
            from accmocap.jobs.worker import Worker

            worker = Worker(settings, app.state.sessions, app.state.blobs)
            worker.start_thread()
        app.state.worker = worker
        try:
            yield
        finally:
            if worker is not None:
                worker.stop()
            engine.dispose()

    app = FastAPI(
        title="accmocap",
        version=__version__,
        summary="Accelerometer motion capture over a sound card: uploads, decoding, sessions.",
        lifespan=lifespan,
        openapi_url="/api/openapi.json",
        docs_url="/api/docs",
        redoc_url=None,
    )
    app.state.settings = settings
    errors.install(app)

    app.add_middleware(
        RequestLimits,
        allowed_hosts=settings.allowed_hosts,
        max_body_bytes=settings.max_json_bytes,
        body_timeout_s=settings.body_timeout_s,
    )
    app.add_middleware(SecurityHeaders)
    app.add_middleware(TusMethodOverride)
    app.include_router(api_router)
    app.include_router(web.router)
    return app
