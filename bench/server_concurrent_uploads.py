"""Target: 20 concurrent uploads on loopback all complete intact.

Twenty different stereo WAVs (default 20 MB each) go up at once through tus (1 MB PATCHes,
as tus-js-client would send them) to one `accmocap serve --no-worker`; then each recording's
audio is read back and compared by SHA-256. Reports wall time and the server's peak RSS.
Run: `.venv/bin/python bench/server_concurrent_uploads.py [--uploads 20] [--mb 20]`.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import tempfile
import threading
import time
from pathlib import Path

import httpx
import numpy as np
import soundfile as sf
from server_common import OUT, RssSampler, Server, file_chunks

TUS = {"Tus-Resumable": "1.0.0"}


def make_wavs(folder: Path, n: int, mb: float) -> list[Path]:
    frames = int(mb * 1e6 / 4)
    paths = []
    for i in range(n):
        rng = np.random.default_rng(i)
        data = (rng.standard_normal((frames, 2)) * 3000).astype(np.int16)
        path = folder / f"take{i:02d}.wav"
        sf.write(str(path), data, 44100, subtype="PCM_16")
        paths.append(path)
    return paths


def upload(url: str, ws: str, path: Path) -> str:
    with httpx.Client(base_url=url, timeout=300) as http:
        loc = http.post(
            f"{ws}/uploads", headers={**TUS, "Upload-Length": str(path.stat().st_size)}
        ).headers["Location"]
        offset = 0
        for chunk in file_chunks(path, 1 << 20):
            r = http.patch(
                loc,
                content=chunk,
                headers={
                    **TUS,
                    "Upload-Offset": str(offset),
                    "Content-Type": "application/offset+octet-stream",
                },
            )
            assert r.status_code == 204, r.text
            offset = int(r.headers["Upload-Offset"])
        return r.headers["Accmocap-Recording-Id"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--uploads", type=int, default=20)
    ap.add_argument("--mb", type=float, default=20.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        paths = make_wavs(Path(tmp), args.uploads, args.mb)
        with Server(worker=False) as server:
            ids: dict[int, str] = {}
            errors: list[str] = []

            def run(i: int) -> None:
                try:
                    ids[i] = upload(server.url, server.ws, paths[i])
                except Exception as exc:  # noqa: BLE001 - counted and reported
                    errors.append(f"{paths[i].name}: {exc!r}")

            sampler = RssSampler(server.proc.pid)
            sampler.start()
            t0 = time.perf_counter()
            threads = [threading.Thread(target=run, args=(i,)) for i in range(len(paths))]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            seconds = time.perf_counter() - t0
            peak = sampler.stop()
            intact = 0
            with httpx.Client(base_url=server.url, timeout=300) as http:
                for i, rec_id in ids.items():
                    body = http.get(f"{server.ws}/recordings/{rec_id}/audio").content
                    intact += (
                        hashlib.sha256(body).digest()
                        == hashlib.sha256(paths[i].read_bytes()).digest()
                    )
    total_mb = sum(p for p in [args.mb * args.uploads])
    row = {
        "uploads": args.uploads,
        "MB_each": args.mb,
        "completed": len(ids),
        "intact": intact,
        "errors": errors,
        "seconds": round(seconds, 2),
        "MB_per_s": round(total_mb / seconds, 1),
        "rss_peak_MB": round(peak, 1),
    }
    OUT.mkdir(exist_ok=True)
    (OUT / "server_concurrent_uploads.json").write_text(json.dumps(row, indent=1))
    print("| uploads | MB each | completed | intact | s | MB/s | RSS peak |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    print(
        f"| {row['uploads']} | {row['MB_each']:g} | {row['completed']} | {row['intact']} | "
        f"{row['seconds']} | {row['MB_per_s']} | {row['rss_peak_MB']} MB |"
    )
    for e in errors:
        print("error:", e)


if __name__ == "__main__":
    main()
