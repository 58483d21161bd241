"""Request bodies go to disk as they arrive, never held whole in memory."""

from __future__ import annotations

import errno
import os
from collections.abc import Awaitable, Callable
from typing import BinaryIO

from fastapi import Request
from starlette.requests import ClientDisconnect

from accmocap.api.errors import ApiError

OnDurable = Callable[[int], Awaitable[None]]


class BodyTooLarge(ApiError):
    def __init__(self, limit_bytes: int) -> None:
        super().__init__(
            413,
            f"the upload is larger than this server's limit of {limit_bytes} bytes "
            f"({limit_bytes / 1024**3:.1f} GiB): split the recording, or raise "
            "ACCMOCAP_MAX_UPLOAD_BYTES",
        )


def make_durable(fh: BinaryIO) -> None:
    fh.flush()
    os.fsync(fh.fileno())


async def stream_body_to(
    request: Request,
    fh: BinaryIO,
    max_bytes: int,
    *,
    on_durable: OnDurable | None = None,
    durable_every: int = 0,
) -> tuple[int, bool]:
    """Append the body to ``fh``; (bytes written, True if the client went away mid-body).

    Raises BodyTooLarge as soon as more than ``max_bytes`` arrive (what was written stays,
    the caller decides); the flow control of the server (uvicorn) keeps at most a few
    socket buffers in memory. With ``on_durable``, every ``durable_every`` bytes the file is
    fsynced and then ``on_durable(bytes so far)`` is awaited (a resumable upload commits its
    offset there: a crash loses nothing it acknowledged, and keeps nothing it did not count).
    The end of the body is not made durable here: the caller does that before it commits.
    """
    written = 0
    since_durable = 0
    try:
        async for chunk in request.stream():
            if not chunk:
                continue
            if written + len(chunk) > max_bytes:
                keep = max_bytes - written
                if keep > 0:
                    fh.write(chunk[:keep])
                    written += keep
                fh.flush()
                raise BodyTooLarge(max_bytes)
            fh.write(chunk)
            written += len(chunk)
            since_durable += len(chunk)
            if on_durable is not None and durable_every and since_durable >= durable_every:
                make_durable(fh)
                await on_durable(written)
                since_durable = 0
        fh.flush()
    except ClientDisconnect:
        fh.flush()
        return written, True
    except OSError as exc:
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):
            raise ApiError(
                507, "the server's disk is full: ask its operator to free space, then resume"
            ) from exc
        raise
    return written, False


def declared_length(request: Request) -> int | None:
    raw = request.headers.get("content-length")
    if raw is None:
        return None
    if not raw.isascii() or not raw.isdigit() or len(raw) > 19:
        raise ApiError(400, "the Content-Length header is not a non-negative number")
    return int(raw)
