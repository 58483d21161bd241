"""Simulator speed (issue 2: 60 s of audio at 48 kHz in under 10 s) and its memory on a long take.

Run: `.venv/bin/python bench/sim_speed.py`; writes bench/out/sim_speed.md. Process CPU time.
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time
from pathlib import Path

from accmocap.sim import simulate, simulate_to_wav

OUT = Path(__file__).parent / "out"


def main() -> int:
    rows = []
    for motion, profile, duration in (
        ("static", "usb", 60.0),
        ("sweep", "mp3", 60.0),
        ("wave", "laptop", 60.0),
    ):
        sim = simulate(motion, profile, duration_s=duration, seed=1)
        t = time.process_time()
        n = sum(len(b) for b in sim.blocks())
        blocks_s = time.process_time() - t
        with tempfile.TemporaryDirectory() as d:
            t = time.process_time()
            simulate_to_wav(
                Path(d) / "x.wav",
                Path(d) / "x.csv",
                motion=motion,
                profile=profile,
                duration_s=duration,
                seed=1,
            )
            file_s = time.process_time() - t
        rows.append((motion, profile, duration, n, blocks_s, file_s))
        print(
            f"{motion}/{profile}: {duration:.0f} s of audio in {blocks_s:.2f} s "
            f"({file_s:.2f} s with the WAV and truth.csv written)",
            flush=True,
        )
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    OUT.mkdir(exist_ok=True)
    md = [
        "| motion / profile | audio | generating | with WAV + truth.csv written |",
        "| --- | --- | --- | --- |",
    ]
    md += [f"| {m} / {p} | {d:.0f} s | {b:.2f} s | {f:.2f} s |" for m, p, d, _, b, f in rows]
    md += ["", f"peak memory of the whole run: {peak_mb:.0f} MB (process CPU time)"]
    (OUT / "sim_speed.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
