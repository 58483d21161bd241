"""Target: an hour-long recording decoded through the API in under 10 s on one core.

Starts `accmocap serve` pinned to one core (taskset -c 0) with its in-process worker, uploads
the hour-long simulated recording, and times from the upload's answer (job queued) to the
job's `done`, following GET /api/recordings/{id}; also the decoder alone (decode_file) in a
process pinned the same way, and the server's peak RSS while decoding.
Run: `.venv/bin/python bench/server_decode_hour.py [--minutes 60]`.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import httpx
from server_common import OUT, RssSampler, Server, cpu_s, file_chunks, hour_wav

ALONE = """
import sys, time
from accmocap.decode import decode_file
t = time.perf_counter(); r = decode_file(sys.argv[1]); print(time.perf_counter() - t, len(r.t_s))
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=60.0)
    args = ap.parse_args()
    wav = hour_wav(args.minutes)
    env = {"ACCMOCAP_WORKER_POLL_S": "0.05", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    with (
        Server(worker=True, cpus="0", env=env) as server,
        httpx.Client(base_url=server.url, timeout=600) as http,
    ):
        r = http.post(
            f"{server.ws}/recordings",
            content=file_chunks(wav),
            headers={"Content-Type": "audio/wav"},
        )
        rec_id = r.json()["id"]
        t0 = time.perf_counter()
        cpu0 = cpu_s(server.proc.pid)
        sampler = RssSampler(server.proc.pid)
        sampler.start()
        while True:
            rec = http.get(f"{server.ws}/recordings/{rec_id}").json()
            if rec["status"] in ("done", "failed"):
                break
            time.sleep(0.05)
        api_s = time.perf_counter() - t0
        api_cpu_s = cpu_s(server.proc.pid) - cpu0
        peak = sampler.stop()
    out = subprocess.run(
        ["taskset", "-c", "0", sys.executable, "-c", ALONE, str(wav)],
        capture_output=True,
        text=True,
        check=True,
        env={"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
    )
    alone_s, _frames = out.stdout.split()
    row = {
        "recording_min": args.minutes,
        "bytes": wav.stat().st_size,
        "status": rec["status"],
        "error": rec["error"],
        "frames": rec["frame_count"],
        "api_seconds": round(api_s, 2),
        "api_cpu_seconds": round(api_cpu_s, 2),
        "decoder_alone_seconds": round(float(alone_s), 2),
        "rss_peak_MB_while_decoding": round(peak, 1),
    }
    OUT.mkdir(exist_ok=True)
    (OUT / "server_decode_hour.json").write_text(json.dumps(row, indent=1))
    print(
        "| recording | status | frames | queued -> done (wall) | server CPU | decoder alone |"
        " RSS peak |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    print(
        f"| {args.minutes:g} min, {row['bytes'] / 1e6:.0f} MB | {row['status']} | "
        f"{row['frames']} | {row['api_seconds']} s | {row['api_cpu_seconds']} s | "
        f"{row['decoder_alone_seconds']} s | {row['rss_peak_MB_while_decoding']} MB |"
    )


if __name__ == "__main__":
    main()
