"""`accmocap decode` as a user runs it, against merely reading the same file (issue 9, item 8).

For a 20- and a 60-minute 48 kHz 16-bit recording (simulated once, cached in bench/out/), in the
same run and alternating, best of --repeats:

- bare read: a fresh `python` that imports soundfile and reads the file block by block
  (process start to exit, wall clock);
- CLI: `accmocap decode FILE -o frames.csv --quiet` (process start to exit, frames.csv written,
  wall clock), and its peak resident memory (the child's own ru_maxrss);
- worker: `accmocap serve` with its in-process worker (what `make run` starts) decoding the same
  file uploaded to it: the server's peak RSS while it decodes, and its RSS before.

Targets: CLI <= 2x the bare read; CLI and worker <= 200 MB whatever the length (flat).
Neither process is pinned: the CLI reads, decodes and writes on threads of its own, as it does
for a user. `.venv/bin/python bench/decode_end_to_end.py [--minutes 20 60] [--repeats 3]`;
writes bench/out/decode_end_to_end.md and .json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
from server_common import OUT, RssSampler, Server, file_chunks, rss_mb

VENV_BIN = Path(sys.executable).parent

READ = """
import sys, soundfile as sf
n = 0
for b in sf.blocks(sys.argv[1], blocksize=384000, dtype='float32', always_2d=True):
    n += b.shape[0]
"""


def recording(minutes: float) -> Path:
    """The decoder_speed.py recording: static poses, the usb profile, 16-bit."""
    OUT.mkdir(exist_ok=True)
    wav = OUT / f"speed_{minutes:g}min_48k.wav"
    if not wav.exists():
        # simulated in a child process: on Linux a child's ru_maxrss starts from its parent's peak
        # at fork, so simulating in this process would be counted in every measured command's RSS
        t = time.perf_counter()
        tmp = wav.with_suffix(".tmp.wav")
        script = (
            "import sys; from accmocap.sim import simulate_to_wav; "
            "simulate_to_wav(sys.argv[1], None, motion='static', profile='usb', "
            "duration_s=float(sys.argv[2]), seed=7, overrides={'encoding': 'PCM_16'})"
        )
        subprocess.run([sys.executable, "-c", script, str(tmp), str(minutes * 60)], check=True)
        tmp.rename(wav)
        print(f"simulated {minutes:g} min in {time.perf_counter() - t:.1f} s", flush=True)
    return wav


def timed(cmd: list[str]) -> tuple[float, float, float]:
    """Wall seconds from start to exit, the child's peak RSS (MB) and its CPU seconds (user and
    system, all threads: what a loaded machine cannot inflate as it does the wall clock)."""
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise RuntimeError(
            f"{cmd[:3]} failed: {proc.stderr.read().decode() if proc.stderr else ''}"
        )
    return wall, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime


def worker_peak(wav: Path) -> tuple[float, float, int]:
    """(RSS before the decode, peak RSS while the in-process worker decodes, frames), MB."""
    env = {"ACCMOCAP_WORKER_POLL_S": "0.05"}
    with (
        Server(worker=True, env=env) as server,
        httpx.Client(base_url=server.url, timeout=600) as http,
    ):
        idle = rss_mb(server.proc.pid)
        token = http.post("/api/workspaces", json={"name": "bench"}).json()["token"]
        base = f"/api/w/{token}/recordings"
        r = http.post(base, content=file_chunks(wav), headers={"Content-Type": "audio/wav"})
        if r.status_code != 201:
            raise RuntimeError(f"the upload was refused: {r.status_code} {r.text}")
        rec_id = r.json()["id"]
        sampler = RssSampler(server.proc.pid)
        sampler.start()
        while True:
            rec = http.get(f"{base}/{rec_id}").json()
            if rec["status"] in ("done", "failed"):
                break
            time.sleep(0.05)
        peak = sampler.stop()
    if rec["status"] != "done":
        raise RuntimeError(f"the worker failed: {rec['error']}")
    return idle, peak, int(rec["frame_count"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--minutes", type=float, nargs="+", default=[20.0, 60.0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    rows = []
    for minutes in args.minutes:
        wav = recording(minutes)
        reads, clis = [], []
        with tempfile.TemporaryDirectory() as tmp:
            csv = Path(tmp) / "frames.csv"
            cli = [str(VENV_BIN / "accmocap"), "decode", str(wav), "-o", str(csv), "--quiet"]
            for _ in range(args.repeats):  # alternating: both see the same machine
                reads.append(timed([sys.executable, "-c", READ, str(wav)]))
                clis.append(timed(cli))
            with open(csv, "rb") as fh:
                frames = sum(1 for _ in fh) - 1
        idle, peak, worker_frames = worker_peak(wav)
        read_s = min(r[0] for r in reads)
        cli_s = min(c[0] for c in clis)
        row = {
            "minutes": minutes,
            "file_mb": round(wav.stat().st_size / 1e6),
            "frames": frames,
            "worker_frames": worker_frames,
            "read_s": round(read_s, 3),
            "cli_s": round(cli_s, 3),
            "ratio": round(cli_s / read_s, 2),
            "read_peak_mb": round(max(r[1] for r in reads)),
            "cli_peak_mb": round(max(c[1] for c in clis)),
            "read_cpu_s": round(min(r[2] for r in reads), 3),
            "cli_cpu_s": round(min(c[2] for c in clis), 3),
            "load_1min": round(os.getloadavg()[0], 2),
            "worker_idle_mb": round(idle),
            "worker_peak_mb": round(peak),
            "cli_s_all": [round(c[0], 3) for c in clis],
            "read_s_all": [round(r[0], 3) for r in reads],
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    OUT.mkdir(exist_ok=True)
    (OUT / "decode_end_to_end.json").write_text(json.dumps(rows, indent=2))
    md = [
        (
            "48 kHz 16-bit stereo WAV, wall clock from process start to exit, best of "
            f"{args.repeats} (alternating); peak RSS:"
        ),
        "",
        (
            "| recording | bare read | `accmocap decode` (CSV written) | ratio | read RSS "
            "| CLI RSS | worker RSS (before -> peak) | CPU s read / CLI | load |"
        ),
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        md.append(
            f"| {r['minutes']:g} min, {r['file_mb']} MB, {r['frames']} frames | {r['read_s']:.2f} s "
            f"| {r['cli_s']:.2f} s | {r['ratio']:.2f}x | {r['read_peak_mb']} MB "
            f"| {r['cli_peak_mb']} MB | {r['worker_idle_mb']} -> {r['worker_peak_mb']} MB "
            f"| {r['read_cpu_s']:.2f} / {r['cli_cpu_s']:.2f} | {r['load_1min']:g} |"
        )
    md += ["", "Targets: ratio <= 2x; CLI and worker peak <= 200 MB at any length."]
    (OUT / "decode_end_to_end.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
