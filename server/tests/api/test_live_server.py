"""Against a real `accmocap serve` (uvicorn in a subprocess, in-process decode worker):
concurrent resumable uploads arrive intact, progress streams as server-sent events, and
share tokens never reach the log."""

from __future__ import annotations

import hashlib
import json
import threading

import httpx
import numpy as np
import soundfile as sf
from tests.conftest import WorkspaceClient, new_workspace

TUS = {"Tus-Resumable": "1.0.0"}
CHUNK_BYTES = 256 * 1024


def tus_upload(base_url: str, token: str, body: bytes, name: str) -> str:
    with httpx.Client(base_url=base_url, timeout=60) as http:
        import base64

        ws = WorkspaceClient(http, token)

        r = ws.post(
            "/uploads",
            headers={
                **TUS,
                "Upload-Length": str(len(body)),
                "Upload-Metadata": f"filename {base64.b64encode(name.encode()).decode()}",
            },
        )
        assert r.status_code == 201, r.text
        loc = r.headers["Location"]
        offset = 0
        while offset < len(body):
            piece = body[offset : offset + CHUNK_BYTES]
            r = http.patch(
                loc,
                content=piece,
                headers={
                    **TUS,
                    "Upload-Offset": str(offset),
                    "Content-Type": "application/offset+octet-stream",
                },
            )
            assert r.status_code == 204, r.text
            offset = int(r.headers["Upload-Offset"])
        return r.headers["Accmocap-Recording-Id"]


def test_concurrent_uploads_events_and_quiet_logs(start_server, tmp_path, board_wav):
    server = start_server(tmp_path / "data")
    data, rate = sf.read(str(board_wav), dtype="float32")
    bodies = []
    for i in range(6):  # six different files: a mix-up would show
        path = tmp_path / f"take{i}.wav"
        sf.write(str(path), np.roll(data, 37 * i, axis=0), rate, subtype="FLOAT")
        bodies.append(path.read_bytes())
    ids: dict[int, str] = {}
    with httpx.Client(base_url=server.url, timeout=60) as http:
        token = new_workspace(http).token

    def up(i: int) -> None:
        ids[i] = tus_upload(server.url, token, bodies[i], f"take{i}.wav")

    threads = [threading.Thread(target=up, args=(i,)) for i in range(len(bodies))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(ids) == len(bodies)

    with httpx.Client(base_url=server.url, timeout=60) as http:
        ws = WorkspaceClient(http, token)
        for i, rec_id in ids.items():
            audio = ws.get(f"/recordings/{rec_id}/audio").content
            assert hashlib.sha256(audio).digest() == hashlib.sha256(bodies[i]).digest()
            assert ws.get(f"/recordings/{rec_id}").json()["name"] == f"take{i}.wav"

        # server-sent events until the decode ends
        events = []
        with ws.stream("GET", f"/recordings/{ids[0]}/events") as r:
            assert r.headers["content-type"].startswith("text/event-stream")
            name = None
            for line in r.iter_lines():
                if line.startswith("event: "):
                    name = line[7:]
                elif line.startswith("data: "):
                    events.append((name, json.loads(line[6:])))
        assert events[-1][0] == "done" and events[-1][1]["progress"] == 1.0
        progress = [e[1]["progress"] for e in events]
        assert progress == sorted(progress)

        # a share token used in a URL shows up nowhere in the server's log
        s = ws.post("/sessions", json={}).json()
        for token in (s["edit_token"], s["view_token"]):
            assert http.get(f"/api/s/{token}").status_code == 200
        http.get(f"/s/{s['view_token']}")  # the web app's share page
    server.stop()
    log = server.log()
    assert "/api/s/<redacted>" in log and "/api/w/<redacted>/uploads" in log
    assert s["edit_token"] not in log and s["view_token"] not in log and token not in log
