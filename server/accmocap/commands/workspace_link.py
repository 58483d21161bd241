"""The workspace the command line works in, per server: kept in
``$XDG_CONFIG_HOME/accmocap/workspaces.json`` (readable by you alone), made on first use, or
taken from a workspace link someone shared (``--workspace http://host:8000/w/<token>``)."""

from __future__ import annotations

import json
import os
import re
import urllib.error
import urllib.request
from pathlib import Path
from typing import Protocol

from accmocap.errors import UserError

LINK = re.compile(r"^(?P<server>https?://[^/]+)/w/(?P<token>[A-Za-z0-9_-]{16,128})/?$")


def config_file() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "accmocap" / "workspaces.json"


def _load() -> dict[str, str]:
    try:
        data = json.loads(config_file().read_text())
    except (FileNotFoundError, ValueError):
        return {}
    return {k: v for k, v in data.items() if isinstance(k, str) and isinstance(v, str)}


def _save(server: str, token: str) -> None:
    data = _load()
    data[server] = token
    path = config_file()
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as fh:
        json.dump(data, fh, indent=1)


class Readable(Protocol):
    """A body urllib streams: a file, or one counting what it sends."""

    def read(self, n: int = -1, /) -> bytes: ...


def request(method: str, url: str, body: bytes | Readable | None = None, **headers: str) -> dict:
    req = urllib.request.Request(url, data=body, method=method, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=600) as answer:
            return json.loads(answer.read() or b"{}")
    except urllib.error.HTTPError as exc:
        try:
            detail = json.loads(exc.read()).get("detail") or exc.reason
        except ValueError:
            detail = exc.reason
        raise UserError(f"the server answered {exc.code}: {detail}") from None
    except (urllib.error.URLError, ConnectionError) as exc:
        reason = getattr(exc, "reason", exc)
        if body is not None and isinstance(reason, (ConnectionResetError, BrokenPipeError)):
            raise UserError(
                f"the server at {url.split('/api')[0]} closed the connection while the file was "
                "being sent (it refused it before the end, or the network dropped): try again, "
                "or upload it on the app's Upload page to see why"
            ) from None
        raise UserError(
            f"cannot reach the server at {url.split('/api')[0]} ({reason}): is "
            "`accmocap serve` running there? (--server URL)"
        ) from None


def resolve(server: str, link: str | None) -> tuple[str, str, bool]:
    """(server, token, made now): the shared link if given, else the kept one, else a new
    workspace on the server (kept for the next time). A link or kept token is asked of the
    server once, here: one it does not know is one sentence (a UserError)."""
    server = server.rstrip("/")
    if link:
        m = LINK.match(link.strip())
        if m is None:
            raise UserError(
                f"{link[:80]!r} is not a workspace link: it looks like http://host:8000/w/<token>"
            )
        server, token = m["server"], m["token"]
        # kept only once the server knows it: a link cut short must not replace the
        # workspace this user already keeps for that server
        request("GET", f"{server}/api/w/{token}")
        _save(server, token)
        return server, token, False
    token = _load().get(server)
    if token:
        request("GET", f"{server}/api/w/{token}")
        return server, token, False
    made = request(
        "POST",
        f"{server}/api/workspaces",
        json.dumps({"name": "command line"}).encode(),
        **{"Content-Type": "application/json"},
    )
    _save(server, made["token"])
    return server, made["token"], True
