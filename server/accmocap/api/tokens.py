"""Share-link tokens: 256 bits from the OS's CSPRNG; only their SHA-256 is stored."""

from __future__ import annotations

import hashlib
import secrets

TOKEN_BYTES = 32  # 256 bits (the issue asks >= 128)
MAX_TOKEN_CHARS = 128  # longer path segments cannot be tokens: 404 without hashing


def new_token() -> str:
    return secrets.token_urlsafe(TOKEN_BYTES)


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()
