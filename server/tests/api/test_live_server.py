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


def test_slow_headers_and_stalled_bodies_are_cut(start_server, tmp_path):
    """Slowloris: a client that trickles its headers is disconnected after the header
    deadline; one that stops mid-body is cut after the body timeout. Health answers meanwhile."""
    import socket
    import time
    from urllib.parse import urlsplit

    server = start_server(
        tmp_path / "data",
        worker=False,
        env={"ACCMOCAP_HEADER_TIMEOUT_S": "1", "ACCMOCAP_BODY_TIMEOUT_S": "1"},
    )
    url = urlsplit(server.url)
    slow = []
    for _ in range(20):
        s = socket.create_connection((url.hostname, url.port), timeout=5)
        s.sendall(b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-a: ")
        slow.append(s)
    t0 = time.monotonic()
    assert httpx.get(server.url + "/api/health", timeout=5).status_code == 200
    assert time.monotonic() - t0 < 1.0
    time.sleep(1.5)
    for s in slow:
        s.settimeout(3)
        assert s.recv(1024) == b""  # closed by the server
        s.close()
    with httpx.Client(base_url=server.url, timeout=10) as http:
        token = new_workspace(http).token
    s = socket.create_connection((url.hostname, url.port), timeout=5)
    s.sendall(
        f"PUT /api/s/{'q' * 43} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
        "Content-Length: 1000\r\n\r\n{".encode()
    )
    s.settimeout(5)
    t0 = time.monotonic()
    answer = s.recv(4096)
    assert time.monotonic() - t0 < 3.0 and (answer == b"" or b" 4" in answer[:12])
    s.close()
    assert token not in server.log()


def test_the_cli_uploads_into_a_workspace_it_keeps(start_server, tmp_path, board_wav):
    import subprocess
    import sys

    server = start_server(tmp_path / "data", worker=False)
    env = {**__import__("os").environ, "XDG_CONFIG_HOME": str(tmp_path / "config")}
    cmd = [sys.executable, "-m", "accmocap.cli", "upload", str(board_wav), "--server", server.url]
    first = subprocess.run(cmd, check=False, capture_output=True, text=True, env=env, timeout=60)
    assert first.returncode == 0, first.stderr
    assert "made a workspace" in first.stderr
    link = first.stderr.strip().splitlines()[-1].split("workspace: ")[1]
    token = link.rsplit("/w/", 1)[1]
    again = subprocess.run(cmd, check=False, capture_output=True, text=True, env=env, timeout=60)
    assert again.returncode == 0 and "made a workspace" not in again.stderr  # kept
    listed = httpx.get(f"{server.url}/api/w/{token}/recordings").json()
    assert listed["count"] == 2
    config = tmp_path / "config" / "accmocap" / "workspaces.json"
    assert oct(config.stat().st_mode & 0o777) == "0o600"
    # a shared link is adopted; a bad one is one sentence and exit status 2
    with httpx.Client(base_url=server.url) as http:
        shared = new_workspace(http)

    def workspace_gets() -> int:  # GET /api/w/<token> in the access log
        return server.log().count("GET /api/w/<redacted> HTTP")

    gets = workspace_gets()
    third = subprocess.run(
        [*cmd, "--workspace", f"{server.url}/w/{shared.token}"],
        check=False,
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert third.returncode == 0, third.stderr
    assert workspace_gets() - gets == 1  # the link is asked about once, not twice
    assert httpx.get(f"{server.url}/api/w/{shared.token}/recordings").json()["count"] == 1
    # --board: the recording knows its serials from the workspace's board
    serials = {"s1": "c1", "s2": "c2", "s3": "c3", "s4": "c4", "s5": "c5"}
    board = httpx.post(
        f"{server.url}/api/w/{shared.token}/boards", json={"name": "cli", "sensors": serials}
    ).json()
    fourth = subprocess.run(
        [*cmd, "--workspace", f"{server.url}/w/{shared.token}", "--board", board["id"]],
        check=False,
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert fourth.returncode == 0, fourth.stderr
    newest = httpx.get(f"{server.url}/api/w/{shared.token}/recordings").json()["items"][0]
    assert newest["board_id"] == board["id"] and newest["sensors"] == serials
    unknown = subprocess.run(
        [*cmd, "--workspace", f"{server.url}/w/{shared.token}", "--board", "0" * 32],
        check=False,
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert unknown.returncode == 2 and "no board '000" in unknown.stderr
    assert unknown.stderr.count("\n") == 1
    bad = subprocess.run(
        [*cmd, "--workspace", "nope"], check=False, capture_output=True, text=True, env=env
    )
    assert bad.returncode == 2 and "is not a workspace link" in bad.stderr
    assert bad.stderr.count("\n") == 1


def test_the_cli_says_what_is_wrong_before_sending_a_long_file(start_server, tmp_path):
    """A take of a few MB with a board the workspace lacks, or a workspace link cut short: one
    sentence naming the cause (the server refuses such an upload before reading it, and the
    reset connection used to read as "cannot reach the server"), and the workspace this user
    keeps for the server is not replaced by the bad link."""
    import os
    import subprocess
    import sys

    wav = tmp_path / "long.wav"  # 12 MB: far more than the socket buffers hold
    sf.write(wav, np.zeros((1_500_000, 2), dtype=np.float32) + 0.01, 48_000, subtype="FLOAT")
    server = start_server(tmp_path / "data", worker=False)
    env = {**os.environ, "XDG_CONFIG_HOME": str(tmp_path / "config")}

    def upload(*extra: str) -> subprocess.CompletedProcess:
        cmd = [sys.executable, "-m", "accmocap.cli", "upload", str(wav), "--server", server.url]
        return subprocess.run(
            [*cmd, *extra], check=False, capture_output=True, text=True, env=env, timeout=120
        )

    with httpx.Client(base_url=server.url) as http:
        mine = new_workspace(http)
    link = f"{server.url}/w/{mine.token}"
    bad_board = upload("--workspace", link, "--board", "0" * 32)
    assert bad_board.returncode == 2
    assert "no board '000" in bad_board.stderr and "cannot reach" not in bad_board.stderr
    cut = upload("--workspace", link[:-10])
    assert cut.returncode == 2 and "this workspace link is unknown" in cut.stderr
    assert cut.stderr.count("\n") == 1
    # the kept workspace is still mine: a plain upload goes there
    kept = upload()
    assert kept.returncode == 0, kept.stderr
    assert httpx.get(f"{server.url}/api/w/{mine.token}/recordings").json()["count"] == 1
