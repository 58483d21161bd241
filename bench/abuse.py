"""Abuse of a real `accmocap serve` on loopback (issue 11 item 6), bounded loops only:

1. a 160 MB WAV whose header claims 20 MHz: refused, server RSS growth (target < 50 MB);
2. 100 MB bodies to PUT /api/s/<bad token>: refused in < 50 ms with < 10 MB growth (declared
   Content-Length, and chunked without one);
3. 500 progress streams + 500 slowloris sockets at once: /api/health latency throughout
   (target < 1 s);
4. random requests (tus headers, JSON documents, paths) against the live server: 500s (target 0);
   the fuzz suite and the kill -9 test (pytest) with their counts.

`.venv/bin/python bench/abuse.py [--quick]`; writes bench/out/abuse.md and abuse.json.
Run it under the shared lock: `flock /tmp/accmocap-heavy.lock nice .venv/bin/python bench/abuse.py`.
"""

from __future__ import annotations

import argparse
import json
import random
import resource
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from urllib.parse import urlsplit

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parent))
from server_common import OUT, RssSampler, Server, rss_mb

REPO = Path(__file__).resolve().parents[1]
MB = 1_000_000


def _raise_fd_limit() -> None:
    _soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, 8192), hard))


def _connect(server: Server) -> socket.socket:
    u = urlsplit(server.url)
    return socket.create_connection((u.hostname, u.port), timeout=10)


def huge_rate_header(server: Server, tmp: Path, size_mb: int) -> dict:
    path = tmp / "20mhz.wav"
    frames = size_mb * MB // 4
    fmt = struct.pack("<HHIIHH", 1, 2, 20_000_000, 80_000_000, 4, 16)
    with open(path, "wb") as fh:
        fh.write(b"RIFF" + struct.pack("<I", 36 + frames * 4) + b"WAVEfmt " + struct.pack("<I", 16))
        fh.write(fmt + b"data" + struct.pack("<I", frames * 4))
        block = b"\x01\x00\xff\x7f" * (1 << 18)
        fh.writelines(block for _ in range(frames * 4 // len(block)))
    sampler = RssSampler(server.proc.pid)
    sampler.start()
    with open(path, "rb") as fh:
        r = httpx.post(
            f"{server.url}{server.ws}/recordings",
            content=fh,
            headers={"Content-Type": "audio/wav"},
            timeout=120,
        )
    time.sleep(0.5)
    peak = sampler.stop()
    path.unlink()
    count = httpx.get(f"{server.url}{server.ws}/recordings").json()["count"]
    return {
        "case": f"{size_mb} MB WAV, header says 20 MHz",
        "status": r.status_code,
        "refused": r.status_code == 422 and count == 0,
        "detail": r.json()["detail"][:90],
        "rss_growth_MB": round(peak - sampler.start_mb, 1),
        "target": "refused, < 50 MB",
    }


def big_bodies(server: Server, size_mb: int) -> list[dict]:
    rows = []
    body_chunk = b" " * (1 << 16)
    for how in ("Content-Length", "chunked"):
        before = rss_mb(server.proc.pid)
        sampler = RssSampler(server.proc.pid)
        sampler.start()
        times = []
        statuses = set()
        for _ in range(5):
            s = _connect(server)
            head = (
                f"PUT /api/s/{'z' * 43} HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                "Content-Type: application/json\r\n"
            )
            head += (
                f"Content-Length: {size_mb * MB}\r\n\r\n"
                if how == "Content-Length"
                else "Transfer-Encoding: chunked\r\n\r\n"
            )
            t0 = time.perf_counter()
            s.sendall(head.encode())
            sent = 0
            s.setblocking(False)
            answer = b""
            pending = b""
            while sent < size_mb * MB:  # keep sending until the server answers
                try:
                    answer += s.recv(4096)
                except BlockingIOError:
                    pass
                if answer:
                    break
                if not pending:
                    pending = (
                        body_chunk
                        if how == "Content-Length"
                        else f"{len(body_chunk):x}\r\n".encode() + body_chunk + b"\r\n"
                    )
                try:
                    n = s.send(pending)
                    pending, sent = pending[n:], sent + n
                except (BlockingIOError, BrokenPipeError, ConnectionResetError):
                    time.sleep(0.001)
            s.setblocking(True)
            s.settimeout(10)
            while b"\r\n" not in answer:
                answer += s.recv(4096)
            times.append((time.perf_counter() - t0) * 1000)
            statuses.add(answer.split(b" ")[1].decode())
            s.close()
        peak = sampler.stop()
        rows.append(
            {
                "case": f"{size_mb} MB body, {how}, unknown link (x5)",
                "status": ",".join(sorted(statuses)),
                "refused_ms_max": round(max(times), 1),
                "rss_growth_MB": round(max(peak, before) - before, 1),
                "target": "413 in < 50 ms, < 10 MB" if how == "Content-Length" else "413",
            }
        )
    return rows


def streams_and_slowloris(server: Server, streams: int, slow: int, seconds: float) -> dict:
    rec = httpx.post(
        f"{server.url}{server.ws}/recordings",
        content=(REPO / "fixtures" / "static_ideal_48k" / "recording.wav").read_bytes(),
        headers={"Content-Type": "audio/wav"},
        timeout=60,
    ).json()
    path = f"{server.ws}/recordings/{rec['id']}/events"
    socks: list[socket.socket] = []
    answers = {"200": 0, "503": 0, "other": 0}
    for _ in range(streams):
        s = _connect(server)
        s.sendall(f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n".encode())
        socks.append(s)
    for s in socks:
        s.settimeout(10)
        code = s.recv(64).split(b" ")[1].decode()
        answers[code if code in answers else "other"] += 1
    loris = []
    for _ in range(slow):
        s = _connect(server)
        s.sendall(b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        loris.append(s)
    stop = threading.Event()

    def trickle() -> None:  # one byte per socket per second, as slowloris does
        while not stop.wait(1.0):
            for s in loris:
                try:
                    s.send(b"a")
                except OSError:
                    pass

    t = threading.Thread(target=trickle, daemon=True)
    t.start()
    latencies = []
    failures = 0
    deadline = time.monotonic() + seconds
    with httpx.Client(base_url=server.url, timeout=5) as http:
        while time.monotonic() < deadline:
            t0 = time.perf_counter()
            try:
                ok = http.get("/api/health").status_code == 200
            except httpx.HTTPError:
                ok = False
            latencies.append((time.perf_counter() - t0) * 1000)
            failures += not ok
            time.sleep(0.1)
    stop.set()
    t.join()
    closed = 0
    for s in loris:
        s.settimeout(0.5)
        try:
            closed += s.recv(16) == b""
        except TimeoutError:
            pass  # still open
        except OSError:
            closed += 1
        s.close()
    for s in socks:
        s.close()
    latencies.sort()
    return {
        "case": f"{streams} progress streams + {slow} slowloris sockets, {seconds:g} s",
        "streams_served": answers["200"],
        "streams_refused_503": answers["503"],
        "slowloris_closed_by_server": closed,
        "health_requests": len(latencies),
        "health_failures": failures,
        "health_p50_ms": round(latencies[len(latencies) // 2], 1),
        "health_max_ms": round(latencies[-1], 1),
        "target": "health < 1 s throughout",
    }


def random_requests(server: Server, n: int, seed: int = 3) -> dict:
    rng = random.Random(seed)
    alphabet = [chr(c) for c in range(256)] + ["²", "\ud800", "{", "[", '"']
    statuses: dict[str, int] = {}
    with httpx.Client(base_url=server.url, timeout=10) as http:
        loc = http.post(
            f"{server.ws}/uploads", headers={"Tus-Resumable": "1.0.0", "Upload-Length": "100"}
        ).headers["Location"]
        for _ in range(n):
            junk = "".join(rng.choice(alphabet) for _ in range(rng.randrange(0, 30)))
            raw = junk.encode("utf-8", "surrogatepass")
            # header values: no control bytes (the HTTP client refuses those itself)
            hraw = bytes(b for b in raw if b >= 32 and b != 127).strip()
            kind = rng.randrange(5)
            if kind == 0:
                r = http.post(
                    f"{server.ws}/uploads",
                    headers={
                        "Tus-Resumable": "1.0.0",
                        "Upload-Length": hraw,
                        "Upload-Metadata": hraw,
                    },
                )
            elif kind == 1:
                r = http.patch(
                    loc,
                    content=raw,
                    headers={
                        "Tus-Resumable": "1.0.0",
                        "Content-Type": "application/offset+octet-stream",
                        "Upload-Offset": hraw,
                    },
                )
            elif kind == 2:
                depth = rng.randrange(0, 400)
                body = b'{"document": {"name": "' + raw.replace(b'"', b"") + b'", "x": '
                body += b"[" * depth + b"]" * depth + b"}}"
                r = http.post(
                    f"{server.ws}/sessions",
                    content=body,
                    headers={"Content-Type": "application/json"},
                )
            elif kind == 3:
                r = http.get(
                    "/" + junk.encode("utf-8", "surrogatepass").hex()[: rng.randrange(400)]
                )
            else:
                r = http.post(
                    f"{server.ws}/recordings", content=raw, headers={"Content-Type": "audio/wav"}
                )
            key = str(r.status_code)
            statuses[key] = statuses.get(key, 0) + 1
    five = sum(v for k, v in statuses.items() if k.startswith("5") and k != "507")
    return {"case": f"{n} random requests", "statuses": statuses, "http_500s": five}


def pytest_counts() -> dict:
    cmd = [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-p",
        "no:cacheprovider",
        "server/tests/api/test_fuzz.py",
        "server/tests/jobs/test_kill9.py",
    ]
    out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=False, timeout=1200)
    summary = [ln for ln in out.stdout.splitlines() if " passed" in ln or " failed" in ln]
    return {
        "case": "fuzz suite + kill -9 test (pytest)",
        "result": (summary or ["no summary line"])[-1].strip("= "),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="smaller cases, no pytest run")
    args = parser.parse_args()
    _raise_fd_limit()
    import tempfile

    tmp = Path(tempfile.mkdtemp(prefix="accmocap-abuse-"))
    rows: list[dict] = []
    with Server(worker=False) as server:
        rows.append(huge_rate_header(server, tmp, 40 if args.quick else 160))
        rows.extend(big_bodies(server, 100))
        rows.append(streams_and_slowloris(server, 500, 500, 5.0 if args.quick else 15.0))
        rows.append(random_requests(server, 300 if args.quick else 2000))
    if not args.quick:
        rows.append(pytest_counts())
    OUT.mkdir(exist_ok=True)
    (OUT / "abuse.json").write_text(json.dumps(rows, indent=1))
    lines = ["| case | figures | target |", "| --- | --- | --- |"]
    for r in rows:
        figures = ", ".join(f"{k}: {v}" for k, v in r.items() if k not in ("case", "target"))
        lines.append(f"| {r['case']} | {figures} | {r.get('target', '0 × 500')} |")
    text = "\n".join(lines)
    (OUT / "abuse.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
