"""tus 1.0.0: "The X-HTTP-Method-Override request header MUST be ... interpreted as the
request's method". Clients behind proxies that drop PATCH (tus-js-client's
overridePatchMethod) send POST with this header; only the uploads paths honour it."""

from __future__ import annotations

import re
from typing import Any

ALLOWED = {"PATCH", "DELETE", "HEAD", "POST", "OPTIONS", "GET"}
UPLOADS = re.compile(r"^/api/w/[^/]+/uploads(/|$)")


class TusMethodOverride:
    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] == "http" and UPLOADS.match(scope["path"]):
            for name, value in scope.get("headers", []):
                if name == b"x-http-method-override":
                    method = value.decode("latin-1").strip().upper()
                    if method in ALLOWED:
                        scope = {**scope, "method": method}
                    break
        await self.app(scope, receive, send)
