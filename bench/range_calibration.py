"""Range calibration from a sweep, judged on static poses against the simulator's truth.

For every profile and seed: a 60 s sweep recording (every sensor tumbled slowly through all
orientations, with knocks) is range-calibrated (ellipsoid, the default, and the paper's min/max);
then a static recording of the same board (same seed: same sensor errors) is decoded and
calibrated with it, and on the still frames we measure the angle between each sensor's calibrated
reading and its true gravity direction, and | |a| - 1 |. No fit to the truth anywhere. Run:
`.venv/bin/python bench/range_calibration.py [--quick]`; writes bench/out/range_calibration.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from accmocap.decode import decode_file
from accmocap.errors import UserError
from accmocap.mocap.range_cal import calibrate_range
from accmocap.sim import simulate_to_wav
from accmocap.sim.metrics import angle_error_deg, still_frame_mask, truth_at_frames

# (label, profile, overrides): the sound-card profiles, and sensors with cross-axis terms
CASES = [
    ("ideal", "ideal", {}),
    ("laptop", "laptop", {}),
    ("usb", "usb", {}),
    ("mp3", "mp3", {}),
    ("mp3_32k", "mp3_32k", {}),
    ("lowrate 8k", "lowrate", {}),
    ("usb, 3 % cross-axis", "usb", {"cross_axis": 0.03}),
    ("mp3, 3 % cross-axis", "mp3", {"cross_axis": 0.03}),
]


def one(
    profile: str, overrides: dict, seed: int, tmp: Path, sweep_s: float, static_s: float
) -> dict:
    sweep = tmp / "sweep.wav"
    simulate_to_wav(
        sweep,
        None,
        motion="sweep",
        profile=profile,
        duration_s=sweep_s,
        seed=seed,
        overrides=overrides,
    )
    static = tmp / "static.wav"
    truth_csv = tmp / "truth.csv"
    meta = simulate_to_wav(
        static,
        truth_csv,
        motion="static",
        profile=profile,
        duration_s=static_s,
        seed=seed,
        overrides=overrides,
    )
    tv = np.loadtxt(truth_csv, delimiter=",", skiprows=1)
    decoded_sweep = decode_file(sweep)
    decoded = decode_file(static)
    cycle_hz = 1.0 / np.gradient(decoded.t_s)
    truth = truth_at_frames(tv[:, 0], tv[:, 1:], decoded.t_s, cycle_hz)
    still = still_frame_mask(decoded.t_s, meta["segments"], cycle_hz)
    out = {}
    for method in ("ellipsoid", "minmax"):
        try:
            cal = calibrate_range(decoded_sweep, method=method)
        except UserError as exc:
            out[method] = {"error": str(exc)}
            continue
        a = cal.apply(decoded.values)[still]
        err = angle_error_deg(a, truth[still]).ravel()
        # the part of the error that is a fixed rotation of a sensor's frame: gravity alone cannot
        # see it (|a| = 1 either way), and the mounting calibration absorbs it
        rotated = np.empty_like(a)
        for s in range(5):
            p, q = a[:, 3 * s : 3 * s + 3], truth[still][:, 3 * s : 3 * s + 3]
            u, _, vt = np.linalg.svd(p.T @ q)
            d = np.sign(np.linalg.det(u @ vt))
            rot = u @ np.diag([1, 1, d]) @ vt
            rotated[:, 3 * s : 3 * s + 3] = p @ rot
        err_rot = angle_error_deg(rotated, truth[still]).ravel()
        norm = np.abs(np.linalg.norm(a.reshape(-1, 5, 3), axis=2) - 1.0).ravel()
        out[method] = {
            "mean_deg": float(err.mean()),
            "max_deg": float(err.max()),
            "unrotated_mean_deg": float(err_rot.mean()),
            "unrotated_max_deg": float(err_rot.max()),
            "norm_err_mean_g": float(norm.mean()),
            "norm_err_max_g": float(norm.max()),
            "sweep_residual_mean_g": float(np.mean([s.residual_mean_g for s in cal.sensors])),
        }
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="one seed")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--sweep", type=float, default=60.0)
    ap.add_argument("--static", type=float, default=20.0)
    args = ap.parse_args()
    seeds = 1 if args.quick else args.seeds
    rows = []
    t0 = time.time()
    with tempfile.TemporaryDirectory() as d:
        for label, profile, overrides in CASES:
            res = [
                one(profile, overrides, s, Path(d), args.sweep, args.static) for s in range(seeds)
            ]
            row = {"profile": label}
            for method in ("ellipsoid", "minmax"):
                ok = [r[method] for r in res if "error" not in r[method]]
                errs = [r[method]["error"] for r in res if "error" in r[method]]
                row[method] = {
                    "mean_deg": float(np.mean([x["mean_deg"] for x in ok])) if ok else None,
                    "max_deg": float(np.max([x["max_deg"] for x in ok])) if ok else None,
                    "unrotated_mean_deg": float(np.mean([x["unrotated_mean_deg"] for x in ok]))
                    if ok
                    else None,
                    "unrotated_max_deg": float(np.max([x["unrotated_max_deg"] for x in ok]))
                    if ok
                    else None,
                    "norm_err_mean_g": float(np.mean([x["norm_err_mean_g"] for x in ok]))
                    if ok
                    else None,
                    "norm_err_max_g": float(np.max([x["norm_err_max_g"] for x in ok]))
                    if ok
                    else None,
                    "errors": errs,
                }
            rows.append(row)
            e, m = row["ellipsoid"], row["minmax"]
            print(
                f"{label:22s} ellipsoid {e['mean_deg']:.3f} / {e['max_deg']:.3f} deg, "
                f"||a|-1| {e['norm_err_mean_g']:.4f} / {e['norm_err_max_g']:.4f} g   "
                f"minmax {m['mean_deg'] or float('nan'):.3f} / {m['max_deg'] or float('nan'):.3f}"
                + (f"  ERR {e['errors'] + m['errors']}" if e["errors"] or m["errors"] else ""),
                flush=True,
            )
    out = Path(__file__).parent / "out"
    out.mkdir(exist_ok=True)
    (out / "range_calibration.json").write_text(json.dumps(rows, indent=2))
    lines = [
        f"Range calibration from a {args.sweep:.0f} s sweep, judged on {args.static:.0f} s of static",
        f"poses of the same board, still frames, {seeds} seed(s) per profile; no fit to truth.",
        "",
        (
            "| profile | ellipsoid: inclination mean / max | less a fixed rotation | "
            "ellipsoid: abs(abs(a) - 1) mean / max | min/max (paper): inclination mean / max |"
        ),
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        e, m = r["ellipsoid"], r["minmax"]

        def f(x, k1, k2, fmt):
            return "failed" if x[k1] is None else f"{x[k1]:{fmt}} / {x[k2]:{fmt}}"

        lines.append(
            f"| {r['profile']} | {f(e, 'mean_deg', 'max_deg', '.2f')} deg | "
            f"{f(e, 'unrotated_mean_deg', 'unrotated_max_deg', '.2f')} deg | "
            f"{f(e, 'norm_err_mean_g', 'norm_err_max_g', '.4f')} g | "
            f"{f(m, 'mean_deg', 'max_deg', '.2f')} deg |"
        )
    lines.append(f"\n({time.time() - t0:.0f} s)")
    (out / "range_calibration.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
