"""Decoder accuracy over boards x sound cards: the paper's method and ours, side by side.

Static poses from the simulator, every sound-card case of MATRIX on every board of BOARDS (the
slot-15 reference at 0.4, 1.2, 1.65, 2.1 and 2.9 V; the left channel's gain 0, +3 or -3 dB over
the right's, taking turns), a few seeds. Each decoder's frames are given the best per-axis linear
fit to the truth (what a perfect range calibration could do), then the angle between each
sensor's vector and its truth is measured on the still frames. A take is mis-slotted when some
decoded channel correlates better with another channel's truth than with its own (a slot
shifted: DESIGN.md section 1 says never). Then still-only takes (nothing moves) on every card and
board, decoded without and with the board's profile: each must decode right or be refused.

Run: `.venv/bin/python bench/decoder_accuracy.py [--quick]`; writes bench/out/decoder_accuracy.md
and .json. `--keep DIR` keeps the generated takes; `--from DIR` decodes kept takes again (for a
before/after with another checkout's decoder on PYTHONPATH; it then skips what that decoder
lacks, e.g. board profiles).
"""

from __future__ import annotations

import argparse
import inspect
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from accmocap.decode import DecodeError, decode_file
from accmocap.decode.paper import decode_paper_file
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
REFERENCES_V = [0.4, 1.2, 1.65, 2.1, 2.9]  # the boards: where slot 15's reference sits
IMBALANCES_DB = [0.0, 3.0, -3.0]  # the left channel's gain over the right's, taking turns
SUPPLY_V, VOLTS_PER_G = 3.3, 0.66  # the simulator's default board otherwise


def board_overrides(card: int, board: int) -> dict:
    imbalance = IMBALANCES_DB[(card + board) % len(IMBALANCES_DB)]
    return {"reference_volts": REFERENCES_V[board], "imbalance_db": imbalance}


def board_profile(reference_v: float) -> dict:
    return {
        "name": f"ref-{reference_v:g}V",
        "supply_volts": SUPPLY_V,
        "reference_volts": reference_v,
        "sensor_volts_per_g": VOLTS_PER_G,
    }


def mis_slotted(values: np.ndarray, truth: np.ndarray) -> bool:
    """Some decoded channel correlates better with another truth channel than with its own."""
    ok = np.all(np.isfinite(values), axis=1)
    v, t = values[ok], truth[ok]
    if v.shape[0] < 10:
        return False
    v = (v - v.mean(0)) / (v.std(0) + 1e-12)
    t = (t - t.mean(0)) / (t.std(0) + 1e-12)
    corr = np.abs(v.T @ t) / v.shape[0]  # (decoded, truth)
    return bool(np.any(np.argmax(corr, axis=1) != np.arange(corr.shape[0])))


def evaluate(res, truth_t, truth_v, meta) -> dict:
    cycle_hz = 1.0 / np.gradient(res.t_s) if len(res) > 2 else meta["cycle_hz"]
    truth = truth_at_frames(truth_t, truth_v, res.t_s, cycle_hz)
    still = still_frame_mask(res.t_s, meta["segments"], cycle_hz)
    fitted = per_axis_linear_fit(res.values[still], truth[still])
    e = angle_error_deg(fitted, truth[still]).ravel()
    return {
        "mean": float(e.mean()),
        "max": float(e.max()),
        "mis_slotted": mis_slotted(res.values, truth),
    }


def _decode(wav: Path, board: dict | None):
    if board is None:
        return decode_file(wav)
    if "board" not in inspect.signature(decode_file).parameters:
        return None  # a decoder from before board profiles
    from accmocap.board_profile import board_from_dict

    return decode_file(wav, board=board_from_dict(board))


def generate(path: Path, motion: str, profile: str, overrides: dict, seed: int, duration_s: float):
    from accmocap.sim import simulate_to_wav

    meta = simulate_to_wav(
        path / "take.wav",
        path / "truth.csv",
        motion=motion,
        profile=profile,
        duration_s=duration_s,
        seed=seed,
        overrides=overrides,
    )
    return meta


def run_moving(path: Path, overrides: dict) -> dict:
    meta = json.loads((path / "truth.json").read_text())
    tv = np.loadtxt(path / "truth.csv", delimiter=",", skiprows=1)
    out = {}
    for name, fn in (("paper", decode_paper_file), ("ours", decode_file)):
        try:
            out[name] = evaluate(fn(path / "take.wav"), tv[:, 0], tv[:, 1:], meta)
        except DecodeError as exc:
            out[name] = {"error": str(exc)}
    return out


def run_still(path: Path, overrides: dict, reference_v: float) -> dict:
    """Outcome of a still take: 'right (how)', 'refused' or 'WRONG' (a shifted start edge or a
    wrong data polarity where the board was given)."""
    inverted_sync = bool(overrides.get("invert_right"))
    inverted_data = bool(overrides.get("invert_left"))
    out = {}
    for name, board in (("no board", None), ("with board", board_profile(reference_v))):
        try:
            res = _decode(path / "take.wav", board)
        except DecodeError as exc:
            out[name] = "refused" if "which sync edge" in str(exc) else f"error: {exc}"
            continue
        if res is None:
            out[name] = "n/a"
            continue
        r = res.report
        edge_ok = (r["sync_polarity"] == "inverted") == inverted_sync
        how = (r.get("start_edge") or {}).get("decided_by", "old rule")
        polarity_ok = (r["data_polarity"] == "inverted") == inverted_data
        if board is not None and r.get("data_polarity_from") == "board profile" and not polarity_ok:
            edge_ok = False
        out[name] = f"right ({how})" if edge_ok else "WRONG"
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="one seed, 10 s per case")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--only", help="run only cards whose label contains this")
    ap.add_argument("--keep", type=Path, help="keep the generated takes in this folder")
    ap.add_argument("--from", dest="from_dir", type=Path, help="decode the takes kept here")
    ap.add_argument("--name", default="decoder_accuracy", help="output file name (bench/out)")
    args = ap.parse_args()
    seeds = 1 if args.quick else args.seeds
    duration = 10.0 if args.quick else args.duration
    t0 = time.time()
    tmp = tempfile.TemporaryDirectory()
    root = args.from_dir or args.keep or Path(tmp.name)
    rows, still_rows = [], []
    for ci, (label, profile, card) in enumerate(MATRIX):
        if args.only and args.only not in label:
            continue
        for bi, ref in enumerate(REFERENCES_V):
            ov = card | board_overrides(ci, bi)
            agg = {"paper": [], "ours": []}
            errs, mis = [], 0
            for seed in range(seeds):
                case = root / f"moving-{ci:02d}-{bi}-{seed}"
                if not args.from_dir:
                    case.mkdir(parents=True, exist_ok=True)
                    generate(case, "static", profile, ov, seed, duration)
                r = run_moving(case, ov)
                for k, found in agg.items():
                    if "error" in r[k]:
                        errs.append(f"{k}: {r[k]['error']}")
                    else:
                        found.append(r[k])
                mis += int(r["ours"].get("mis_slotted", False))
            row = {
                "card": label,
                "reference_v": ref,
                "imbalance_db": ov["imbalance_db"],
                "takes": seeds,
                "mis_slotted": mis,
                "errors": errs,
            }
            for k, lst in agg.items():
                row[k] = {
                    "mean": float(np.mean([x["mean"] for x in lst])) if lst else None,
                    "max": float(np.max([x["max"] for x in lst])) if lst else None,
                }
            rows.append(row)
            case = root / f"still-{ci:02d}-{bi}"
            if not args.from_dir:
                case.mkdir(parents=True, exist_ok=True)
                generate(case, "still", profile, ov, 0, min(duration, 10.0))
            s = run_still(case, ov, ref)
            still_rows.append({"card": label, "reference_v": ref} | s)
            o = row["ours"]
            print(
                f"{label:26s} {ref:4.2f} V {ov['imbalance_db']:+.0f} dB  ours "
                f"{o['mean'] if o['mean'] is not None else float('nan'):6.3f} / "
                f"{o['max'] if o['max'] is not None else float('nan'):6.3f}  mis {mis}  still "
                f"{s['no board']} | {s['with board']}" + (f"  ERR {errs}" if errs else ""),
                flush=True,
            )
    write(rows, still_rows, seeds, duration, args.name, time.time() - t0)
    return 0


def write(rows, still_rows, seeds, duration, name, elapsed) -> None:
    out = Path(__file__).parent / "out"
    out.mkdir(exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps({"moving": rows, "still": still_rows}, indent=2))

    def fmt(x):
        return "failed" if x["mean"] is None else f"{x['mean']:.2f} / {x['max']:.2f}"

    cards = list(dict.fromkeys(r["card"] for r in rows))
    refs = REFERENCES_V
    by = {(r["card"], r["reference_v"]): r for r in rows}
    lines = [
        (
            f"Static poses, {seeds} seed(s) x {duration:.0f} s per case, still frames, after a "
            "per-axis linear fit to truth. Inclination error of our decoder in degrees, mean / max;"
        ),
        "a * marks a mis-slotted take (a decoded channel closer to another's truth), `failed` a",
        "take it refused. Board: the reference's voltage and, in brackets, the left channel's",
        "gain over the right's.",
        "",
        "| card | " + " | ".join(f"{v:g} V" for v in refs) + " | paper's method at 1.2 V |",
        "| --- |" + " --- |" * (len(refs) + 1),
    ]
    for c in cards:
        cells = []
        for v in refs:
            r = by.get((c, v))
            if r is None:
                cells.append("")
                continue
            star = " *" if r["mis_slotted"] else ""
            cells.append(f"{fmt(r['ours'])} ({r['imbalance_db']:+.0f} dB){star}")
        paper = by.get((c, 1.2))
        lines.append(
            f"| {c} | " + " | ".join(cells) + f" | {fmt(paper['paper']) if paper else ''} |"
        )
    ok = [r for r in rows if r["ours"]["mean"] is not None]
    worst_mean = max((r["ours"]["mean"] for r in ok), default=float("nan"))
    worst_max = max((r["ours"]["max"] for r in ok), default=float("nan"))
    mis = sum(r["mis_slotted"] for r in rows)
    failed = sum(1 for r in rows if r["ours"]["mean"] is None)
    lines += [
        "",
        (
            f"ours, worst case: mean {worst_mean:.3f}, max {worst_max:.3f} degrees; "
            f"{mis} mis-slotted takes of {sum(r['takes'] for r in rows)}; {failed} cases failed"
        ),
        "",
        (
            "Still-only takes (nothing moves), without | with the board's profile: decoded right "
            "(and what told the start edge), refused, or WRONG."
        ),
        "",
        "| card | " + " | ".join(f"{v:g} V" for v in refs) + " |",
        "| --- |" + " --- |" * len(refs),
    ]
    sby = {(r["card"], r["reference_v"]): r for r in still_rows}
    for c in cards:
        cells = []
        for v in refs:
            r = sby.get((c, v))
            cells.append(f"{r['no board']} \\| {r['with board']}" if r else "")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    outcomes = [r[k] for r in still_rows for k in ("no board", "with board")]
    lines += [
        "",
        (
            f"still takes: {sum(o.startswith('right') for o in outcomes)} right, "
            f"{sum(o == 'refused' for o in outcomes)} refused, "
            f"{sum(o == 'WRONG' for o in outcomes)} wrong, of {len(outcomes)}"
        ),
        f"({elapsed:.0f} s)",
    ]
    (out / f"{name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[-4:]))


if __name__ == "__main__":
    sys.exit(main())
