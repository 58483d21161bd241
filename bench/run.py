"""`make bench`: every benchmark of the project, one after another, and a summary.

Each benchmark is a script of its own (run them alone while working on one thing); this runs
them all, in a quiet moment of the machine, and gathers their Markdown tables into
bench/out/SUMMARY.md. Accuracy and speed targets live here, not in timed unit tests.
`.venv/bin/python bench/run.py [--quick] [--only NAME]`.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
OUT = HERE / "out"

# name, command, the Markdown it writes (relative to bench/out), what it measures
BENCHES = [
    (
        "simulator speed",
        [sys.executable, "bench/sim_speed.py"],
        "sim_speed.md",
        "60 s of audio at 48 kHz generated, and written with its truth (issue 2)",
    ),
    (
        "decoder accuracy",
        [sys.executable, "bench/decoder_accuracy.py"],
        "decoder_accuracy.md",
        "static poses over boards x sound cards, paper's method vs ours; still takes (issues 3, 9)",
    ),
    (
        "range calibration",
        [sys.executable, "bench/range_calibration.py"],
        "range_calibration.md",
        "a sweep's range calibration judged on static poses (issue 3)",
    ),
    (
        "decoder speed",
        [sys.executable, "bench/decoder_speed.py"],
        "decoder_speed.md",
        "real-time factor, read-time ratio, peak memory on 20 minutes at 48 kHz (issue 3)",
    ),
    (
        "decode end to end",
        [sys.executable, "bench/decode_end_to_end.py"],
        "decode_end_to_end.md",
        "`accmocap decode` as a user runs it vs a bare read; CLI and worker memory (issue 9)",
    ),
    (
        "server upload memory",
        [sys.executable, "bench/server_upload_memory.py"],
        None,
        "a 600 MB upload, server RSS (issue 4)",
    ),
    (
        "server concurrent uploads",
        [sys.executable, "bench/server_concurrent_uploads.py"],
        None,
        "20 concurrent uploads intact (issue 4)",
    ),
    (
        "server hour decode",
        [sys.executable, "bench/server_decode_hour.py"],
        None,
        "an hour-long recording decoded through the API (issue 4)",
    ),
    (
        "export speed",
        [sys.executable, "bench/export_speed.py"],
        "export_speed.md",
        "an hour-long take to BVH on one core, streamed; GLB and CSV (issue 13)",
    ),
    (
        "server abuse",
        [sys.executable, "bench/abuse.py"],
        "abuse.md",
        "a 20 MHz header, 100 MB bodies, streams + slowloris, random requests (issue 11)",
    ),
    (
        "review page",
        ["npx", "--prefix", "web", "vite-node", "web/bench/review-browser.ts"],
        "review_browser.md",
        "an hour played on the review page, CPU throttled 4x; first view of the hour (issue 15)",
    ),
    (
        "review draw",
        ["npx", "--prefix", "web", "vite-node", "web/bench/review-draw.ts"],
        "review_draw.md",
        "the review page's WebGL draw part by part (floor, lights, materials, multisampling, adaptive resolution), CPU throttled 4x (issue 15)",
    ),
    (
        "retiming",
        [sys.executable, "bench/retiming.py"],
        "retiming.md",
        "timing error of `accmocap retime` against a known warp, and a 10-minute take's speed (issue 14)",
    ),
    (
        "retiming on the page",
        ["npm", "--prefix", "web", "run", "--silent", "bench:retime-dtw"],
        None,
        "the peak timeline's dtw job (its worker's work) in Node, a 6 s and a 30 s take, the 30 s one also with the pose held 2 s at each end (issue 14)",
    ),
    (
        "retiming on the page, rapid edits",
        ["npm", "--prefix", "web", "run", "--silent", "bench:retime-dtw-edits"],
        None,
        "the peak timeline's dtw after rapid edits: the last edit's wait, a stale job run to its end or its worker ended (issue 14)",
    ),
    (
        "web demultiplexer speed",
        ["npm", "--prefix", "web", "run", "--silent", "bench"],
        None,
        "the TypeScript demultiplexer in Node (issue 5) and the solver (issue 6)",
    ),
]

QUICK = {
    "decoder accuracy": ["--quick"],
    "range calibration": ["--quick"],
    "decoder speed": ["--minutes", "5", "--repeats", "1"],
    "export speed": ["--quick"],
    "decode end to end": ["--minutes", "5", "--repeats", "1"],
    "server abuse": ["--quick"],
    "retiming": ["--quick"],
    "retiming on the page": ["--", "--runs", "3"],
    "retiming on the page, rapid edits": ["--", "--trials", "2"],
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer seeds and shorter files")
    ap.add_argument("--only", help="run only benchmarks whose name contains this")
    args = ap.parse_args()
    OUT.mkdir(exist_ok=True)
    summary = ["# Benchmarks", "", time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), ""]
    failed = 0
    for name, cmd, md, what in BENCHES:
        if args.only and args.only not in name:
            continue
        if cmd[0] == "npm" and (shutil.which("npm") is None or not _has_npm_bench()):
            print(f"-- {name}: skipped (no `bench` script in web/package.json)")
            continue
        cmd = cmd + (QUICK.get(name, []) if args.quick else [])
        print(f"== {name}: {what}", flush=True)
        t0 = time.time()
        proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=False)
        took = time.time() - t0
        print(proc.stdout[-3000:], end="")
        if proc.returncode != 0:
            failed += 1
            print(proc.stderr[-3000:], file=sys.stderr)
        summary += [
            f"## {name} ({took:.0f} s{', FAILED' if proc.returncode else ''})",
            "",
            what,
            "",
        ]
        text = (OUT / md).read_text() if md and (OUT / md).exists() else proc.stdout[-4000:]
        summary += [text.strip(), ""]
    (OUT / "SUMMARY.md").write_text("\n".join(summary) + "\n")
    print(f"summary: {OUT / 'SUMMARY.md'}")
    return 1 if failed else 0


def _has_npm_bench() -> bool:
    import json

    pkg = json.loads((REPO / "web" / "package.json").read_text())
    return "bench" in pkg.get("scripts", {})


if __name__ == "__main__":
    sys.exit(main())
