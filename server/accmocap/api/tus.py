"""The tus 1.0.0 protocol's headers: parsing what a client sends, and what every answer says.
Pure functions (no database, no files), so the fuzz suite can drive them directly."""

from __future__ import annotations

import base64
import binascii
import re

from fastapi import Request

from accmocap.api.errors import ApiError

TUS_VERSION = "1.0.0"
TUS_EXTENSIONS = "creation,creation-with-upload,creation-defer-length,termination"
OFFSET_TYPE = "application/offset+octet-stream"
MAX_METADATA_CHARS = 4096
MAX_INT_DIGITS = 19  # fits a signed 64-bit integer (BigInteger columns)
_ASCII_DIGITS = re.compile(r"[0-9]{1,19}")  # str.isdigit() also takes "²" and "١"


def headers(**extra: str) -> dict[str, str]:
    """The headers of every tus answer, plus ``extra`` (Upload-Offset=..., Location=...)."""
    out = {"Tus-Resumable": TUS_VERSION, "Cache-Control": "no-store"}
    out.update({k.replace("_", "-"): v for k, v in extra.items()})
    return out


def error(status: int, detail: str, **extra: str) -> ApiError:
    return ApiError(status, detail, headers(**extra))


def media_type(request: Request) -> str:
    """The request's Content-Type without parameters, lower case ("" when absent)."""
    return request.headers.get("content-type", "").split(";")[0].strip().lower()


def require_version(version: str | None) -> None:
    if version != TUS_VERSION:
        shown = (version or "missing")[:40]
        raise ApiError(
            412,
            f"Tus-Resumable is {shown!r}: this server speaks tus {TUS_VERSION}",
            {"Tus-Version": TUS_VERSION, "Tus-Resumable": TUS_VERSION},
        )


def parse_int(name: str, raw: str | None, *, required: bool) -> int | None:
    """A non-negative decimal header (ASCII digits only, at most 19 of them)."""
    if raw is None:
        if required:
            raise error(400, f"the {name} header is missing")
        return None
    if _ASCII_DIGITS.fullmatch(raw) is None:
        raise error(400, f"the {name} header must be a non-negative integer, not {raw[:40]!r}")
    return int(raw)


def parse_metadata(raw: str | None) -> dict[str, str]:
    """``Upload-Metadata: filename d29yZC53YXY=,sensors QTEsQjI=`` -> {key: decoded text}."""
    if not raw:
        return {}
    if len(raw) > MAX_METADATA_CHARS:
        raise error(400, "the Upload-Metadata header is too long (4096 characters at most)")
    out: dict[str, str] = {}
    for pair in raw.split(","):
        bits = pair.strip().split(" ")
        if not bits[0] or len(bits) > 2:
            raise error(400, "Upload-Metadata must be 'key base64value' pairs, comma-separated")
        value = ""
        if len(bits) == 2:
            try:
                value = base64.b64decode(bits[1], validate=True).decode("utf-8")
            except (binascii.Error, ValueError):  # non-ASCII text is a ValueError
                raise error(
                    400, f"Upload-Metadata: the value of {bits[0][:40]!r} is not base64 UTF-8"
                ) from None
        text = bits[0] + value
        if any(ord(c) < 32 or ord(c) == 127 or 0xD800 <= ord(c) <= 0xDFFF for c in text):
            raise error(400, "Upload-Metadata: control characters (such as NUL) are not allowed")
        out[bits[0]] = value
    return out


def format_metadata(meta: dict[str, str]) -> str:
    return ",".join(
        f"{k} {base64.b64encode(v.encode()).decode()}" if v else k for k, v in meta.items()
    )
