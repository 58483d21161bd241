"""Write the demultiplexer's cross-language vectors (kind `demux.decode`).

Each vector is a short simulated recording (a WAV beside the JSON, made by accmocap.sim) and the
frames the Python batch decoder makes of it: the TypeScript demultiplexer (web/src/dsp) must make
the same frames, to the tolerance, from the same file. The cases cover what the decoder must
find out for itself: DC coupling, first and second order coupling, 8 kHz with ringing
correction, a resampled MP3 recorder, inverted and swapped channels, and a dropped run of samples
with a pulled cable; boards with the reference elsewhere and unequal channel gains; a still take
refused, and one decoded with a board profile. Run from the repository root: `.venv/bin/python shared/vectors/generate_demux.py`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from accmocap.board_profile import board_from_dict
from accmocap.decode import DecodeError, decode_file
from accmocap.sim import simulate_to_wav

HERE = Path(__file__).resolve().parent
KIND = "demux.decode"

# name, description, profile, overrides, duration_s, seed, motion, board profile (or None)
CASES = [
    ("ideal_48k", "DC-coupled ideal card at 48 kHz, float samples; nothing moves, so the start "
     "edge is told from the sensors' noise", "ideal", {}, 1.5, 1, "static", None),
    ("usb_12hz_2nd_48k", "two-stage 12 Hz coupling at 48 kHz, 16-bit", "usb",
     {"encoding": "PCM_16"}, 1.5, 2, "static", None),
    ("laptop_5_2hz_44k", "5 Hz coupling plus a 2 Hz digital high-pass at 44.1 kHz", "laptop", {},
     1.5, 3, "static", None),
    ("mp3_src_22k", "an MP3 recorder: 44.1 kHz resampled to 22.05 kHz, 20 Hz coupling, noisy",
     "mp3", {}, 2.0, 2, "static", None),
    ("lowrate_8k_ringing", "8 kHz with 10 Hz second-order coupling: the ringing correction is on",
     "lowrate", {}, 2.0, 7, "static", None),
    ("swapped_inverted_32k", "channels swapped, both inverted, 15 Hz second order at 32 kHz",
     "mp3_32k", {"swap": 1, "invert_left": 1, "invert_right": 1}, 2.0, 8, "static", None),
    ("drop_and_silence_22k", "a dropped run of samples and a 0.3 s pulled cable at 22.05 kHz",
     "usb", {"sample_rate": 22050, "encoding": "PCM_16", "silence_at_s": 1.4, "silence_s": 0.3,
             "drop_rate_per_min": 60, "run_min_samples": 60, "run_max_samples": 120}, 2.5, 7,
     "static", None),
    # other boards (issue 9): the reference elsewhere, the two channels' gains unequal
    ("ref_1v65_usb_48k", "a board with the reference at mid-supply (1.65 V, the sensors' zero g) "
     "and the left channel 3 dB louder, 16-bit", "usb",
     {"encoding": "PCM_16", "reference_volts": 1.65, "imbalance_db": 3.0}, 2.0, 14, "static",
     None),
    ("ref_0v4_laptop_44k", "reference at 0.4 V, left 3 dB quieter, both channels inverted",
     "laptop", {"reference_volts": 0.4, "imbalance_db": -3.0, "invert_left": 1, "invert_right": 1},
     2.0, 17, "static", None),
    ("ref_2v9_mp3_22k", "reference at 2.9 V (above zero g), left 3 dB louder, MP3 recorder",
     "mp3", {"reference_volts": 2.9, "imbalance_db": 3.0}, 2.0, 19, "static", None),
    ("still_mp3_22k_refused", "nothing moves on a noisy 22 kHz recorder and no board profile: "
     "refused (which edge starts the cycle cannot be told)", "mp3", {}, 1.5, 4, "still", None),
    ("still_mp3_22k_board", "nothing moves on a noisy recorder, reference at 2.1 V, only the left "
     "channel inverted; the board profile tells the start edge and the data polarity", "mp3",
     {"reference_volts": 2.1, "invert_left": 1}, 1.5, 4, "still",
     {"name": "ref-2v1", "supply_volts": 3.3, "reference_volts": 2.1, "sensor_volts_per_g": 0.66}),
]


def main() -> None:
    out = HERE / KIND
    out.mkdir(exist_ok=True)
    for name, description, profile, overrides, duration_s, seed, motion, board in CASES:
        wav = out / f"{name}.wav"
        simulate_to_wav(wav, None, motion=motion, profile=profile, duration_s=duration_s,
                        seed=seed, overrides=overrides)
        inp = {"file": f"{KIND}/{name}.wav"} | ({"board": board} if board else {})
        about = f"{description} ({profile} profile, {motion}, {duration_s} s, seed {seed})."
        try:
            result = decode_file(wav, board=board_from_dict(board) if board else None)
        except DecodeError as exc:
            assert "which sync edge starts the cycle" in str(exc), exc
            vector = {"kind": KIND, "name": name, "description": about,
                      "generator": "shared/vectors/generate_demux.py", "input": inp,
                      "expected": {"frames": 0, "refused": True}, "tolerance": {"abs": 2e-5}}
            (out / f"{name}.json").write_text(json.dumps(vector, indent=1) + "\n")
            print(f"{name}: refused ({exc})")
            continue
        r = result.report
        c = r["coupling"]
        vector = {
            "kind": KIND,
            "name": name,
            "description": about,
            "generator": "shared/vectors/generate_demux.py",
            "input": inp,
            "expected": {
                "frames": len(result),
                "refused": False,
                "start_edge": r["start_edge"]["decided_by"],
                "data_polarity_from": r["data_polarity_from"],
                "t_s": [round(float(t), 9) for t in result.t_s],
                "values": [[round(float(v), 7) for v in row] for row in result.values],
                "flags": [int(f) for f in result.flags],
                "swapped_channels": r["swapped_channels"],
                "sync_polarity": r["sync_polarity"],
                "data_polarity": r["data_polarity"],
                "coupling_order": c["order"],
                "ringing_corrected": r["ringing_corrected"],
                "gaps": len(r["gaps"]),
            },
            # values in full-scale units: 2e-5 FS is about 1e-4 g, 0.006 degrees
            "tolerance": {"abs": 2e-5},
        }
        (out / f"{name}.json").write_text(json.dumps(vector, indent=1) + "\n")
        print(f"{name}: {len(result)} frames, {wav.stat().st_size / 1024:.0f} KiB, "
              f"coupling order {c['order']} at {c['corner_hz']:.2f} Hz, flags "
              f"{np.unique(result.flags).tolist()}")


if __name__ == "__main__":
    main()
