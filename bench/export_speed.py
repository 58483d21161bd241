"""Export speed (issue 13: an hour-long take to BVH in under 10 s on one core, streamed).

A synthetic take on the demo session's rig (five sensors swinging, twist keys; see
server/tests/export/takes.py) of 10 and 60 minutes at 59.7 Hz, exported at 60 fps, each in a
process of its own pinned to one core with one BLAS thread. Reported: CPU time (the target:
one core's work) and wall time of the export (solve, smoothing, writing), the file's size, and
the process's peak memory above its baseline: the output is written block by block, so memory
follows the take's input frames, not the file. Also the GLB and CSV of the hour.
`.venv/bin/python bench/export_speed.py [--quick]`; writes bench/out/export_speed.md.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
OUT = HERE / "out"
TARGET_S = 10.0


def child(minutes: float, fmt: str, path: str) -> None:
    import resource
    import time

    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    sys.path.insert(0, str(REPO / "server" / "tests" / "export"))
    import accmocap.export.bvh
    import accmocap.export.csv
    import accmocap.export.gltf  # noqa: F401  (imported before the baseline: not the export's)
    from accmocap.export import write_export
    from accmocap.export.pose import export_frames, take_source
    from takes import demo_document, synthetic_take

    doc = demo_document()
    t, v = synthetic_take(doc, duration_s=60 * minutes)
    base_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    w, c = time.perf_counter(), time.process_time()
    source = take_source(doc, t, v)
    frames = export_frames(source, 60)
    write_export(path, fmt, source, frames)
    wall, cpu = time.perf_counter() - w, time.process_time() - c
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        json.dumps(
            {
                "frames": frames.count,
                "wall_s": wall,
                "cpu_s": cpu,
                "bytes": os.path.getsize(path),
                "extra_mb": peak_mb - base_mb,
                "take_mb": v.nbytes / 2**20,
            }
        )
    )


def run(minutes: float, fmt: str, tmp: Path) -> dict:
    env = {
        **os.environ,
        "OMP_NUM_THREADS": "1",
        "OPENBLAS_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    path = tmp / f"take.{fmt}"
    out = subprocess.run(
        [sys.executable, __file__, "--child", str(minutes), fmt, str(path)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    path.unlink(missing_ok=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    import tempfile

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="10 and 20 minutes instead of 10 and 60")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(float(args.child[0]), args.child[1], args.child[2])
        return 0
    long_min = 20.0 if args.quick else 60.0
    cases = [(10.0, "bvh"), (long_min, "bvh"), (long_min, "glb"), (long_min, "csv")]
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for minutes, fmt in cases:
            r = run(minutes, fmt, Path(d))
            rows.append((minutes, fmt, r))
            print(
                f"{minutes:.0f} min -> {fmt}: {r['wall_s']:.2f} s wall, {r['cpu_s']:.2f} s CPU, "
                f"{r['bytes'] / 2**20:.0f} MB file, +{r['extra_mb']:.0f} MB",
                flush=True,
            )
    md = [
        "| take | format | frames | wall | CPU | file | peak memory above the take's frames |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for minutes, fmt, r in rows:
        md.append(
            f"| {minutes:.0f} min | {fmt} | {r['frames']} | {r['wall_s']:.2f} s | "
            f"{r['cpu_s']:.2f} s | {r['bytes'] / 2**20:.0f} MB | {r['extra_mb']:.0f} MB |"
        )
    hour = next(r for m, f, r in rows if f == "bvh" and m == long_min)
    ten = rows[0][2]
    # one core's work is the process's CPU time (pinned to one core, one BLAS thread); wall time
    # also counts waiting for that core while other jobs share the machine (load below)
    ok = hour["cpu_s"] < TARGET_S * long_min / 60
    load = os.getloadavg()[0]
    md += [
        "",
        (
            f"target: an hour to BVH in under {TARGET_S:.0f} s on one core: "
            f"{'met' if ok else 'NOT met'} ({hour['cpu_s']:.2f} s of CPU for {long_min:.0f} min, "
            f"{hour['wall_s']:.2f} s wall at a load average of {load:.1f} on "
            f"{os.cpu_count()} cores); "
            f"memory {ten['extra_mb']:.0f} MB for 10 min, {hour['extra_mb']:.0f} MB for "
            f"{long_min:.0f} min (the BVH is written block by block; GLB keys are held, "
            "16 bytes per bone and frame)"
        ),
    ]
    OUT.mkdir(exist_ok=True)
    (OUT / "export_speed.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
