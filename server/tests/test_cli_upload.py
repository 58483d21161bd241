"""`accmocap upload`'s progress: the bar follows the bytes urllib reads to send (the live
server tests in tests/api/test_live_server.py send real files through it)."""

from __future__ import annotations

import io

from accmocap.commands.upload import _Counted


def test_the_progress_follows_the_bytes_read_and_ends_at_one():
    seen: list[float] = []
    body = _Counted(io.BytesIO(b"x" * 20_000), 20_000, seen.append)
    sent = b""
    while chunk := body.read(8192):  # http.client's block size
        sent += chunk
    assert sent == b"x" * 20_000
    assert seen[:3] == [8192 / 20_000, 16384 / 20_000, 1.0]
    assert seen == sorted(seen) and seen[-1] == 1.0
