"""Helpers for the server benchmarks (bench/server_*.py): a real `accmocap serve` in a
subprocess on a free loopback port, and its resident memory sampled from /proc."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Self

import httpx

OUT = Path(__file__).resolve().parent / "out"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return 0.0


def cpu_s(pid: int) -> float:
    """User + system CPU seconds a process has used (all its threads)."""
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class RssSampler(threading.Thread):
    """Peak VmRSS of a process, sampled every 20 ms (MB)."""

    def __init__(self, pid: int) -> None:
        super().__init__(daemon=True)
        self.pid, self.peak_mb, self.start_mb = pid, 0.0, rss_mb(pid)
        self._halt = threading.Event()

    def run(self) -> None:
        while not self._halt.wait(0.02):
            try:
                self.peak_mb = max(self.peak_mb, rss_mb(self.pid))
            except FileNotFoundError:
                return

    def stop(self) -> float:
        self._halt.set()
        self.join()
        return self.peak_mb


class Server:
    """`accmocap serve` with its own data folder; ``cpus`` pins it (taskset)."""

    def __init__(
        self, worker: bool = True, cpus: str | None = None, env: dict[str, str] | None = None
    ) -> None:
        self.data = Path(tempfile.mkdtemp(prefix="accmocap-bench-"))
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        cmd = [
            sys.executable,
            "-m",
            "accmocap.cli",
            "serve",
            "--port",
            str(self.port),
            "--data",
            str(self.data),
            "--log-level",
            "warning",
        ]
        if not worker:
            cmd.append("--no-worker")
        if cpus:
            cmd = ["taskset", "-c", cpus, *cmd]
        self.log = open(self.data / "server.log", "wb")  # noqa: SIM115 - lives with the server
        self.proc = subprocess.Popen(
            cmd, stdout=self.log, stderr=subprocess.STDOUT, env={**os.environ, **(env or {})}
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if httpx.get(self.url + "/api/health", timeout=1).status_code == 200:
                    made = httpx.post(self.url + "/api/workspaces", json={"name": "bench"})
                    self.ws = f"/api/w/{made.json()['token']}"  # the workspace's API prefix
                    return
            except httpx.HTTPError:
                time.sleep(0.1)
        self.close()
        raise RuntimeError("the server did not start")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self.log.close()
        shutil.rmtree(self.data, ignore_errors=True)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def hour_wav(minutes: float = 60.0, profile: str = "laptop") -> Path:
    """A simulated recording (cached in bench/out): an hour at 44.1 kHz 16-bit is ~635 MB."""
    from accmocap.sim import simulate_to_wav

    OUT.mkdir(exist_ok=True)
    path = OUT / f"server_{profile}_{minutes:g}min.wav"
    if not path.exists():
        print(f"simulating {minutes:g} min ({profile}) -> {path} ...", flush=True)
        tmp = path.with_suffix(".tmp.wav")
        simulate_to_wav(tmp, motion="wave", profile=profile, duration_s=minutes * 60.0, seed=7)
        tmp.rename(path)
    return path


def file_chunks(path: Path, chunk_bytes: int = 1 << 20):
    with open(path, "rb") as fh:
        while chunk := fh.read(chunk_bytes):
            yield chunk
