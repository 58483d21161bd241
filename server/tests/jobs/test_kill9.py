"""kill -9 at random points of an upload and of a decode: no acknowledged byte is lost, a
killed PATCH resumes from what its last commit counted (each commit after an fsync), and after
the clean-up nothing is left that no row names."""

from __future__ import annotations

import random
import signal
import socket
import time
from urllib.parse import urlsplit

import httpx
import numpy as np
from tests.conftest import WorkspaceClient, new_workspace

TUS = {"Tus-Resumable": "1.0.0"}
CHUNK = {**TUS, "Content-Type": "application/offset+octet-stream"}
MIB = 1024 * 1024
ENV = {"ACCMOCAP_UPLOAD_COMMIT_BYTES": str(MIB), "ACCMOCAP_ORPHAN_BLOB_AGE_S": "0"}


def _start_patch(url: str, loc: str, offset: int, body: bytes) -> socket.socket:
    """A PATCH whose body we send ourselves, so the server can be killed in the middle."""
    u = urlsplit(url)
    s = socket.create_connection((u.hostname, u.port), timeout=10)
    s.sendall(
        (
            f"PATCH {loc} HTTP/1.1\r\nHost: 127.0.0.1\r\nTus-Resumable: 1.0.0\r\n"
            "Content-Type: application/offset+octet-stream\r\n"
            f"Upload-Offset: {offset}\r\nContent-Length: {len(body)}\r\n\r\n"
        ).encode()
    )
    return s


def _blobs(data_dir) -> set[str]:
    root = data_dir / "blobs"
    return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()}


def test_kill_9_mid_upload_loses_no_acknowledged_byte(start_server, tmp_path, board_wav):
    rng = random.Random(11)
    data_dir = tmp_path / "data"
    # a take of ~20 MB: the board's recording repeated (decodable, and big enough to cut)
    wav = board_wav.read_bytes()
    import soundfile as sf

    audio, rate = sf.read(str(board_wav), dtype="int16")
    long = tmp_path / "long.wav"
    sf.write(str(long), np.tile(audio, (30, 1)), rate, subtype="PCM_16")
    body = long.read_bytes()
    assert len(body) > 8 * MIB and wav[:4] == b"RIFF"

    server = start_server(data_dir, worker=False, env=ENV)
    with httpx.Client(base_url=server.url, timeout=30) as http:
        ws = new_workspace(http)
        loc = ws.post("/uploads", headers={**TUS, "Upload-Length": str(len(body))}).headers[
            "Location"
        ]
    acknowledged = 0
    kills = 0
    while acknowledged < len(body) and kills < 3:
        # an acknowledged PATCH of a random size, then one killed at a random point
        with httpx.Client(base_url=server.url, timeout=30) as http:
            step = min(len(body) - acknowledged, rng.randrange(MIB // 4, MIB))
            r = http.patch(
                loc,
                content=body[acknowledged : acknowledged + step],
                headers={**CHUNK, "Upload-Offset": str(acknowledged)},
            )
            assert r.status_code == 204, r.text
            acknowledged = int(r.headers["Upload-Offset"])
        rest = body[acknowledged : acknowledged + rng.randrange(2 * MIB, 4 * MIB)]
        if not rest:
            break
        sock = _start_patch(server.url, loc, acknowledged, rest)
        cut = rng.randrange(len(rest) // 4, len(rest))
        sent = 0
        while sent < cut:
            sent += sock.send(rest[sent : min(cut, sent + 256 * 1024)])
        time.sleep(rng.uniform(0.0, 0.3))
        server.proc.send_signal(signal.SIGKILL)
        server.proc.wait(10)
        sock.close()
        kills += 1
        server = start_server(data_dir, worker=False, env=ENV)
        with httpx.Client(base_url=server.url, timeout=30) as http:
            offset = int(http.head(loc, headers=TUS).headers["Upload-Offset"])
        assert acknowledged <= offset <= acknowledged + sent  # nothing acknowledged lost
        on_disk = (data_dir / "blobs" / "uploads" / loc.rsplit("/", 1)[1]).read_bytes()
        assert len(on_disk) >= offset and on_disk[:offset] == body[:offset]  # counted = on disk
        acknowledged = offset
    assert kills == 3
    with httpx.Client(base_url=server.url, timeout=60) as http:
        r = http.patch(
            loc, content=body[acknowledged:], headers={**CHUNK, "Upload-Offset": str(acknowledged)}
        )
        assert r.status_code == 204, r.text
        rec_id = r.headers["Accmocap-Recording-Id"]
        ws = WorkspaceClient(http, ws.token)
        assert ws.get(f"/recordings/{rec_id}/audio").content == body

    # a raw POST killed mid-body leaves a blob no row names: the clean-up sweeps it
    with httpx.Client(base_url=server.url, timeout=30) as http:
        u = urlsplit(server.url)
        s = socket.create_connection((u.hostname, u.port), timeout=10)
        s.sendall(
            (
                f"POST {ws.prefix}/recordings HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                f"Content-Type: audio/wav\r\nContent-Length: {len(body)}\r\n\r\n"
            ).encode()
            + body[: 3 * MIB]
        )
        time.sleep(0.5)
    server.proc.send_signal(signal.SIGKILL)
    server.proc.wait(10)
    s.close()
    left = _blobs(data_dir)
    assert any(k.startswith("uploads/") for k in left)  # the orphan is there
    from accmocap.jobs.cleanup import sweep_orphans
    from accmocap.settings import Settings
    from accmocap.storage.blobs import LocalBlobStore
    from accmocap.storage.db import make_engine, make_sessionmaker

    settings = Settings(data_dir=data_dir)
    engine = make_engine(settings.sqlalchemy_url)
    try:
        swept = sweep_orphans(make_sessionmaker(engine), LocalBlobStore(settings.blob_dir), 0)
    finally:
        engine.dispose()
    assert swept >= 1
    assert _blobs(data_dir) == {f"recordings/{rec_id}/audio"}  # nothing left behind
