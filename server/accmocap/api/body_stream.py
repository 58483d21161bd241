"""Request bodies go to disk as they arrive, never held whole in memory."""

from __future__ import annotations

import errno
from typing import BinaryIO

from fastapi import Request
from starlette.requests import ClientDisconnect

from accmocap.api.errors import ApiError


class BodyTooLarge(ApiError):
    def __init__(self, limit_bytes: int) -> None:
        super().__init__(
            413,
            f"the upload is larger than this server's limit of {limit_bytes} bytes "
            f"({limit_bytes / 1024**3:.1f} GiB): split the recording, or raise "
            "ACCMOCAP_MAX_UPLOAD_BYTES",
        )


async def stream_body_to(request: Request, fh: BinaryIO, max_bytes: int) -> tuple[int, bool]:
    """Append the body to ``fh``; (bytes written, True if the client went away mid-body).

    Raises BodyTooLarge as soon as more than ``max_bytes`` arrive (what was written stays,
    the caller decides); the flow control of the server (uvicorn) keeps at most a few
    socket buffers in memory.
    """
    written = 0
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
    try:
        value = int(raw)
    except ValueError:
        raise ApiError(400, "the Content-Length header is not a number") from None
    if value < 0:
        raise ApiError(400, "the Content-Length header is negative")
    return value
