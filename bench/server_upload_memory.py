"""Target: a 600 MB upload with the server's resident memory staying under 150 MB.

Uploads the hour-long simulated recording (~635 MB, 44.1 kHz 16-bit) to a fresh
`accmocap serve --no-worker`, once as a raw POST /api/recordings body and once through tus
(PATCH in 64 MB chunks), sampling the server process's VmRSS every 20 ms.
Run: `.venv/bin/python bench/server_upload_memory.py [--minutes 60]`.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time

import httpx
from server_common import OUT, RssSampler, Server, file_chunks, hour_wav

TUS = {"Tus-Resumable": "1.0.0"}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument(
        "--with-worker",
        action="store_true",
        help="the default `serve` (in-process decode worker), not --no-worker",
    )
    args = ap.parse_args()
    wav = hour_wav(args.minutes)
    size = wav.stat().st_size
    sha = hashlib.sha256(wav.read_bytes()).hexdigest()
    rows = []
    with (
        Server(worker=args.with_worker) as server,
        httpx.Client(base_url=server.url, timeout=600) as http,
    ):
        for how in ("POST /api/recordings", "tus PATCH 64 MB chunks"):
            sampler = RssSampler(server.proc.pid)
            sampler.start()
            t0 = time.perf_counter()
            if how.startswith("POST"):
                r = http.post(
                    f"{server.ws}/recordings",
                    content=file_chunks(wav),
                    headers={"Content-Type": "audio/wav"},
                )
                rec_id = r.json()["id"]
            else:
                loc = http.post(
                    f"{server.ws}/uploads", headers={**TUS, "Upload-Length": str(size)}
                ).headers["Location"]
                offset = 0
                for chunk in file_chunks(wav, 64 << 20):
                    r = http.patch(
                        loc,
                        content=chunk,
                        headers={
                            **TUS,
                            "Upload-Offset": str(offset),
                            "Content-Type": "application/offset+octet-stream",
                        },
                    )
                    offset = int(r.headers["Upload-Offset"])
                rec_id = r.headers["Accmocap-Recording-Id"]
            seconds = time.perf_counter() - t0
            peak = sampler.stop()
            got = hashlib.sha256()
            with http.stream("GET", f"{server.ws}/recordings/{rec_id}/audio") as resp:
                for part in resp.iter_bytes(1 << 20):
                    got.update(part)
            rows.append(
                {
                    "upload": how,
                    "bytes": size,
                    "seconds": round(seconds, 2),
                    "MB_per_s": round(size / 1e6 / seconds, 1),
                    "rss_before_MB": round(sampler.start_mb, 1),
                    "rss_peak_MB": round(peak, 1),
                    "intact": got.hexdigest() == sha,
                }
            )
    OUT.mkdir(exist_ok=True)
    (OUT / "server_upload_memory.json").write_text(json.dumps(rows, indent=1))
    print("| upload | MB | s | MB/s | RSS before | RSS peak | intact |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(
            f"| {r['upload']} | {r['bytes'] / 1e6:.0f} | {r['seconds']} | {r['MB_per_s']} | "
            f"{r['rss_before_MB']} MB | {r['rss_peak_MB']} MB | {r['intact']} |"
        )


if __name__ == "__main__":
    main()
