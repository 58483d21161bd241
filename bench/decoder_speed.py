"""Decoder speed and memory on a long recording, next to merely streaming it through soundfile.

Makes (once, cached in bench/out/) a 20-minute 48 kHz 16-bit recording with the `usb` profile,
then, each in a fresh process pinned to one core, times (a) reading it block by block with
soundfile and (b) decoding it, and reads each process's peak resident memory. Run:
`.venv/bin/python bench/decoder_speed.py [--minutes 20]`; writes bench/out/decoder_speed.md.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

OUT = Path(__file__).parent / "out"

# CPU time of the process (one core; what other processes on the machine do costs it little)
READ = """
import sys, time, resource, soundfile as sf
t = time.process_time()
n = 0
for b in sf.blocks(sys.argv[1], blocksize=384000, dtype='float32', always_2d=True):
    n += b.shape[0]
dt = time.process_time() - t
print(dt, n, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""

DECODE = """
import sys, time, resource
from accmocap.decode import decode_file
t = time.process_time()
r = decode_file(sys.argv[1])
dt = time.process_time() - t
print(dt, len(r), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def run(code: str, path: Path) -> tuple[float, int, float]:
    cmd = [sys.executable, "-c", code, str(path)]
    if os.path.exists("/usr/bin/taskset"):
        cmd = ["taskset", "-c", "0"] + cmd
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split()
    return float(out[0]), int(out[1]), int(out[2]) / 1024.0  # s, count, MB


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--minutes", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    OUT.mkdir(exist_ok=True)
    wav = OUT / f"speed_{args.minutes:g}min_48k.wav"
    if not wav.exists():
        from accmocap.sim import simulate_to_wav

        t = time.perf_counter()
        simulate_to_wav(
            wav,
            None,
            motion="static",
            profile="usb",
            duration_s=args.minutes * 60,
            seed=7,
            overrides={"encoding": "PCM_16"},
        )
        print(f"simulated {args.minutes:g} min in {time.perf_counter() - t:.1f} s", flush=True)
    duration = args.minutes * 60
    reads = [run(READ, wav) for _ in range(args.repeats)]
    decodes = [run(DECODE, wav) for _ in range(args.repeats)]
    read_s = min(r[0] for r in reads)
    dec_s = min(d[0] for d in decodes)
    rows = {
        "duration_s": duration,
        "file_mb": wav.stat().st_size / 1e6,
        "read_s": read_s,
        "decode_s": dec_s,
        "frames": decodes[0][1],
        "real_time_factor": duration / dec_s,
        "decode_over_read": dec_s / read_s,
        "read_peak_mb": max(r[2] for r in reads),
        "decode_peak_mb": max(d[2] for d in decodes),
    }
    (OUT / "decoder_speed.json").write_text(json.dumps(rows, indent=2))
    md = [
        (
            f"{args.minutes:g}-minute 48 kHz 16-bit stereo WAV ({rows['file_mb']:.0f} MB), one core (process CPU time), "
            f"best of {args.repeats}:"
        ),
        "",
        "| what | time | real-time factor | peak memory (RSS) |",
        "| --- | --- | --- | --- |",
        (
            f"| streaming read (soundfile) | {read_s:.2f} s | {duration / read_s:.0f}x | "
            f"{rows['read_peak_mb']:.0f} MB |"
        ),
        (
            f"| decode | {dec_s:.2f} s | {rows['real_time_factor']:.0f}x | "
            f"{rows['decode_peak_mb']:.0f} MB |"
        ),
        "",
        f"decode / read = {rows['decode_over_read']:.2f}; {rows['frames']} frames",
    ]
    (OUT / "decoder_speed.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
