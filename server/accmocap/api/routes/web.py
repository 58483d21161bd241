"""The built web app (web/dist) at /: files as they are, client routes fall back to
index.html; without a build, a plain page says how to make one."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, Request
from fastapi.responses import FileResponse, HTMLResponse, Response

from accmocap.api.errors import ApiError

router = APIRouter(include_in_schema=False)

NO_BUILD_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>accmocap</title></head>
<body><h1>accmocap</h1>
<p>The API is running at <a href="/api/health">/api/health</a>, but the web app is not built.
Run <code>make web-build</code> (or <code>make run</code>) and reload.</p></body></html>
"""


MAX_PATH_CHARS = 255  # longer paths name no file of the build (and no client route)


@router.api_route("/{path:path}", methods=["GET", "HEAD"])
def web_app(path: str, request: Request) -> Response:
    if path == "api" or path.startswith("api/"):
        raise ApiError(404, f"no API route /{path[:200]}")
    dist: Path = request.app.state.settings.web_dist.resolve()
    index = dist / "index.html"
    if not index.is_file():
        return HTMLResponse(NO_BUILD_PAGE)
    if "\x00" in path or len(path) > MAX_PATH_CHARS or any(len(p) > 200 for p in path.split("/")):
        raise ApiError(404, "no such page: the address holds a NUL character or is too long")
    if path:
        try:
            candidate = (dist / path).resolve()
            found = dist in candidate.parents and candidate.is_file()
        except (OSError, ValueError):  # a name the file system refuses
            found = False
        if found:
            cache = (
                "public, max-age=31536000, immutable"
                if path.startswith("assets/")
                else ("no-cache")
            )
            return FileResponse(candidate, headers={"Cache-Control": cache})
    return FileResponse(index, headers={"Cache-Control": "no-cache"})
