"""Decoder accuracy over the sound-card matrix: the paper's method and ours, side by side.

Static poses from the simulator, every profile and override of the matrix, a few seeds. Each
decoder's frames are given the best per-axis linear fit to the truth (what a perfect range
calibration could do), then the angle between each sensor's vector and its truth is measured on
the still frames. Run: `.venv/bin/python bench/decoder_accuracy.py [--quick]`; writes
bench/out/decoder_accuracy.md and .json.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from accmocap.decode import DecodeError, decode_file
from accmocap.decode.paper import decode_paper_file
from accmocap.sim import simulate_to_wav
from accmocap.sim.metrics import (
    angle_error_deg,
    per_axis_linear_fit,
    still_frame_mask,
    truth_at_frames,
)

# (label, profile, overrides)
MATRIX: list[tuple[str, str, dict]] = [
    ("ideal 48k", "ideal", {}),
    ("laptop 44.1k, 5+2 Hz", "laptop", {}),
    ("usb 48k, 12 Hz 2nd", "usb", {}),
    ("mp3 22.05k (SRC), 20 Hz", "mp3", {}),
    ("mp3 32k, 15 Hz 2nd", "mp3_32k", {}),
    ("8k, 10 Hz 2nd", "lowrate", {}),
    ("2 Hz 1st, 48k", "usb", {"hp_hz": 2, "hp_order": 1}),
    ("10 Hz 1st, 44.1k", "laptop", {"hp_hz": 10, "hp2_hz": 0}),
    ("20 Hz 1st, 48k", "usb", {"hp_hz": 20, "hp_order": 1}),
    ("20 Hz 2nd, 48k", "usb", {"hp_hz": 20, "hp_order": 2}),
    ("25 Hz 2nd, 48k", "usb", {"hp_hz": 25, "hp_order": 2}),
    ("25 Hz 2nd, 22.05k", "usb", {"hp_hz": 25, "hp_order": 2, "sample_rate": 22050}),
    ("25 Hz 2nd, 8k", "lowrate", {"hp_hz": 25, "hp_order": 2}),
    ("20 Hz 2nd, 96k", "usb", {"hp_hz": 20, "hp_order": 2, "sample_rate": 96000}),
    ("noise -70 dBFS, 16 bit", "usb", {"noise_dbfs": -70, "encoding": "PCM_16"}),
    ("noise -70 dBFS, 8k", "lowrate", {"noise_dbfs": -70}),
    ("clock +8 %", "usb", {"clock_offset": 0.08}),
    ("clock -8 %", "laptop", {"clock_offset": -0.08}),
    ("left inverted", "usb", {"invert_left": 1}),
    ("right inverted", "laptop", {"invert_right": 1}),
    ("both inverted", "mp3", {"invert_left": 1, "invert_right": 1}),
    ("swapped", "usb", {"swap": 1}),
    ("swapped + both inverted", "laptop", {"swap": 1, "invert_left": 1, "invert_right": 1}),
]


def errors(result, truth_t, truth_v, meta) -> np.ndarray:
    cycle_hz = 1.0 / np.gradient(result.t_s) if len(result) > 2 else meta["cycle_hz"]
    truth = truth_at_frames(truth_t, truth_v, result.t_s, cycle_hz)
    still = still_frame_mask(result.t_s, meta["segments"], cycle_hz)
    fitted = per_axis_linear_fit(result.values[still], truth[still])
    return angle_error_deg(fitted, truth[still]).ravel()


def run_case(profile: str, overrides: dict, seed: int, duration_s: float, tmp: Path) -> dict:
    wav = tmp / "case.wav"
    truth_csv = tmp / "truth.csv"
    meta = simulate_to_wav(
        wav,
        truth_csv,
        motion="static",
        profile=profile,
        duration_s=duration_s,
        seed=seed,
        overrides=overrides,
    )
    tv = np.loadtxt(truth_csv, delimiter=",", skiprows=1)
    truth_t, truth_v = tv[:, 0], tv[:, 1:]
    out = {}
    for name, fn in (("paper", decode_paper_file), ("ours", decode_file)):
        try:
            res = fn(wav)
            e = errors(res, truth_t, truth_v, meta)
            out[name] = {"mean": float(e.mean()), "max": float(e.max()), "n": int(e.size)}
        except DecodeError as exc:
            out[name] = {"error": str(exc)}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="one seed, 10 s per case")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--only", help="run only cases whose label contains this")
    args = ap.parse_args()
    seeds = 1 if args.quick else args.seeds
    duration = 10.0 if args.quick else args.duration
    rows = []
    t0 = time.time()
    with tempfile.TemporaryDirectory() as d:
        for label, profile, overrides in MATRIX:
            if args.only and args.only not in label:
                continue
            agg = {"paper": [], "ours": []}
            errs = []
            for seed in range(seeds):
                r = run_case(profile, overrides, seed, duration, Path(d))
                for k, found in agg.items():
                    if "error" in r[k]:
                        errs.append(f"{k}: {r[k]['error']}")
                    else:
                        found.append(r[k])
            row = {"case": label, "profile": profile, "overrides": overrides}
            for k, lst in agg.items():
                row[k] = {
                    "mean": float(np.mean([x["mean"] for x in lst])) if lst else None,
                    "max": float(np.max([x["max"] for x in lst])) if lst else None,
                }
            row["errors"] = errs
            rows.append(row)
            p, o = row["paper"], row["ours"]
            print(
                f"{label:28s} paper {p['mean'] or float('nan'):7.3f} / {p['max'] or float('nan'):7.3f}"
                f"   ours {o['mean'] or float('nan'):6.3f} / {o['max'] or float('nan'):6.3f}"
                + (f"  ERR {errs}" if errs else ""),
                flush=True,
            )
    out = Path(__file__).parent / "out"
    out.mkdir(exist_ok=True)
    (out / "decoder_accuracy.json").write_text(json.dumps(rows, indent=2))
    lines = [
        f"Static poses, {seeds} seed(s) x {duration:.0f} s per case, still frames, after a per-axis",
        "linear fit to truth. Inclination error in degrees, mean / max.",
        "",
        "| case | paper's method | ours |",
        "| --- | --- | --- |",
    ]
    for r in rows:

        def fmt(x):
            return "failed" if x["mean"] is None else f"{x['mean']:.2f} / {x['max']:.2f}"

        lines.append(f"| {r['case']} | {fmt(r['paper'])} | {fmt(r['ours'])} |")
    worst_mean = max((r["ours"]["mean"] or 99) for r in rows)
    worst_max = max((r["ours"]["max"] or 99) for r in rows)
    lines += [
        "",
        f"ours, worst case: mean {worst_mean:.3f}, max {worst_max:.3f} degrees",
        f"({time.time() - t0:.0f} s)",
    ]
    (out / "decoder_accuracy.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[-2:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
