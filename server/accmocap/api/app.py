"""The FastAPI application: the API under /api, the web app at /.

``create_app(settings)`` builds it; its lifespan applies migrations, opens the database and
the blob store, and (by default) starts the in-process decode worker.
"""

from __future__ import annotations

import logging
from contextlib import asynccontextmanager

from fastapi import APIRouter, FastAPI

from accmocap import __version__
from accmocap.api import errors, log_redact
from accmocap.api.method_override import TusMethodOverride
from accmocap.api.routes import (
    clips,
    demo,
    exports,
    health,
    recordings,
    sensors,
    sessions,
    uploads,
    web,
)
from accmocap.settings import Settings
from accmocap.storage.blobs import LocalBlobStore
from accmocap.storage.db import make_engine, make_sessionmaker
from accmocap.storage.migrate import upgrade

log = logging.getLogger("accmocap.api")

api_router = APIRouter(prefix="/api")
api_router.include_router(health.router)
api_router.include_router(recordings.router)
api_router.include_router(uploads.router)
api_router.include_router(sensors.router)
api_router.include_router(sessions.router)
api_router.include_router(demo.router)
api_router.include_router(exports.router)
api_router.include_router(clips.router)


class SecurityHeaders:
    """Pure ASGI (request bodies stream through untouched). Share links are capabilities:
    ``Referrer-Policy: no-referrer`` keeps them from leaking to other sites."""

    HEADERS = ((b"referrer-policy", b"no-referrer"), (b"x-content-type-options", b"nosniff"))

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message) -> None:
            if message["type"] == "http.response.start":
                present = {k.lower() for k, _ in message.get("headers", [])}
                extra = [(k, v) for k, v in self.HEADERS if k not in present]
                message = {**message, "headers": [*message.get("headers", []), *extra]}
            await send(message)

        await self.app(scope, receive, send_with_headers)


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    log_redact.install()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        if settings.migrate_on_start:
            upgrade(settings.sqlalchemy_url)
        engine = make_engine(settings.sqlalchemy_url)
        app.state.engine = engine
        app.state.sessions = make_sessionmaker(engine)
        app.state.blobs = LocalBlobStore(settings.blob_dir)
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

    app.add_middleware(SecurityHeaders)
    app.add_middleware(TusMethodOverride)
    app.include_router(api_router)
    app.include_router(web.router)
    return app
