"""What every request passes before a route sees it (pure ASGI, so bodies stream untouched):

- the Host header must name this server (``allowed_hosts``: a DNS-rebinding page in a
  browser sends its own name and is refused);
- a body that is not an upload is refused past ``max_json_bytes`` while it streams, before it
  is parsed or any token is looked up (an upload route streams to disk under its own limit);
- a JSON body must parse, hold no lone surrogate and nest at most ``jsonsafe.MAX_DEPTH``
  levels;
- a body that pauses longer than ``body_timeout_s`` is cut (the route sees a disconnect).

And the server's own connection handling (``GuardedH11``): a client that does not finish its
request headers within ``header_timeout_s`` is disconnected (slowloris).
"""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any

from uvicorn.protocols.http.h11_impl import H11Protocol

from accmocap import jsonsafe

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

# routes that stream their body to disk under max_upload_bytes
_UPLOAD_PATH = re.compile(r"^/api/w/[^/]+/(uploads(/[^/]+)?|recordings)/?$")


async def _answer(send: Send, status: int, detail: str, headers: list | None = None) -> None:
    body = json.dumps({"detail": detail}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
                (b"connection", b"close"),
                *(headers or []),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})


def _host_of(scope: Scope) -> str:
    for name, value in scope.get("headers", ()):
        if name == b"host":
            host = value.decode("latin-1").strip().lower()
            if host.startswith("["):  # [::1]:8000
                return host.split("]")[0] + "]"
            return host.rsplit(":", 1)[0] if host.count(":") == 1 else host
    return ""


class RequestLimits:
    def __init__(
        self,
        app: ASGIApp,
        *,
        allowed_hosts: list[str],
        max_body_bytes: int,
        body_timeout_s: float,
    ) -> None:
        self.app = app
        self.any_host = "*" in allowed_hosts
        self.allowed_hosts = {h.lower() for h in allowed_hosts}
        self.max_body_bytes = max_body_bytes
        self.body_timeout_s = body_timeout_s

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        host = _host_of(scope)
        if not self.any_host and host not in self.allowed_hosts:
            await _answer(
                send,
                421,
                f"this server does not answer to the host name {host[:80]!r}: open it by an "
                "allowed name, or add this one to ACCMOCAP_ALLOWED_HOSTS",
            )
            return
        headers = dict(scope.get("headers", ()))
        method = scope["method"]
        if method in ("POST", "PATCH") and _UPLOAD_PATH.match(scope["path"]):
            await self.app(scope, self._timed(receive), send)
            return
        declared = headers.get(b"content-length")
        if declared is not None:
            text = declared.decode("latin-1")
            if not (text.isascii() and text.isdigit()) or int(text) > self.max_body_bytes:
                await self._too_large(send, text)
                return
        if method in ("GET", "HEAD", "OPTIONS", "DELETE") and declared in (None, b"0"):
            await self.app(scope, receive, send)  # no body: nothing to read ahead
            return
        chunks: list[bytes] = []
        size = 0
        timed = self._timed(receive)
        while True:
            message = await timed()
            if message["type"] == "http.disconnect":
                if message.get("timed_out"):
                    await _answer(
                        send,
                        408,
                        f"the request body stopped arriving for {self.body_timeout_s:g} s: "
                        "send it again",
                    )
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body_bytes:
                await self._too_large(send, str(size))
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        ctype = headers.get(b"content-type", b"").split(b";")[0].strip().lower()
        if body and (ctype == b"application/json" or ctype.endswith(b"+json")):
            problem = _json_problem(body)
            if problem is not None:
                await _answer(send, 422, problem)
                return
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _too_large(self, send: Send, size: str) -> None:
        await _answer(
            send,
            413,
            f"the request body ({size[:20]} bytes) is larger than this server takes for it "
            f"({self.max_body_bytes} bytes): send less",
        )

    def _timed(self, receive: Receive) -> Receive:
        """``receive`` that reports a disconnect when the body pauses too long (only while
        the body is still coming: after it, receive waits for the disconnect by design)."""
        done = False

        async def timed() -> Message:
            nonlocal done
            if done:
                return await receive()
            try:
                message = await asyncio.wait_for(receive(), self.body_timeout_s)
            except TimeoutError:
                done = True
                return {"type": "http.disconnect", "timed_out": True}
            if message["type"] != "http.request" or not message.get("more_body", False):
                done = True
            return message

        return timed


def _json_problem(body: bytes) -> str | None:
    try:
        value = json.loads(body)
    except RecursionError:
        return f"the JSON is nested more than {jsonsafe.MAX_DEPTH} levels deep: flatten it"
    except ValueError as exc:
        return f"the body is not JSON ({str(exc)[:80]}): send a JSON document"
    try:
        jsonsafe.check_input(value)
    except ValueError as exc:
        return str(exc)
    return None


class GuardedH11(H11Protocol):
    """uvicorn's h11 protocol with a deadline for each request's headers: a client that
    trickles them (slowloris) is disconnected after ``header_timeout_s``."""

    header_timeout_s = 10.0
    _header_timer: asyncio.TimerHandle | None = None

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._arm()

    def _arm(self) -> None:
        self._disarm()
        self._waiting_for = self.cycle
        self._header_timer = self.loop.call_later(self.header_timeout_s, self._headers_late)

    def _disarm(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def _headers_late(self) -> None:
        self._header_timer = None
        if not self.transport.is_closing():
            self.transport.close()

    def handle_events(self) -> None:
        super().handle_events()
        if self._header_timer is not None and self.cycle is not self._waiting_for:
            self._disarm()  # a request's headers arrived

    def on_response_complete(self) -> None:
        super().on_response_complete()
        self._arm()  # the next request on this connection has the same deadline

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)


def guarded_h11(header_timeout_s: float) -> type[GuardedH11]:
    return type("GuardedH11", (GuardedH11,), {"header_timeout_s": header_timeout_s})
