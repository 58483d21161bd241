"""Write the demultiplexer's cross-language vectors (kind `demux.decode`).

Each vector is a short simulated recording (a WAV beside the JSON, made by accmocap.sim) and the
frames the Python batch decoder makes of it: the TypeScript demultiplexer (web/src/dsp) must make
the same frames, to the tolerance, from the same file. The cases cover what the decoder must
find out for itself: DC coupling, first and second order coupling, 8 kHz with ringing
correction, a resampled MP3 recorder, inverted and swapped channels, and a dropped run of samples
with a pulled cable. Run from the repository root: `.venv/bin/python shared/vectors/generate_demux.py`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from accmocap.decode import decode_file
from accmocap.sim import simulate_to_wav

HERE = Path(__file__).resolve().parent
KIND = "demux.decode"

# name, description, profile, overrides, duration_s, seed
CASES = [
    ("ideal_48k", "DC-coupled ideal card at 48 kHz, float samples", "ideal", {}, 1.5, 1),
    ("usb_12hz_2nd_48k", "two-stage 12 Hz coupling at 48 kHz, 16-bit", "usb",
     {"encoding": "PCM_16"}, 1.5, 2),
    ("laptop_5_2hz_44k", "5 Hz coupling plus a 2 Hz digital high-pass at 44.1 kHz", "laptop", {},
     1.5, 3),
    ("mp3_src_22k", "an MP3 recorder: 44.1 kHz resampled to 22.05 kHz, 20 Hz coupling, noisy",
     "mp3", {}, 1.5, 4),
    ("lowrate_8k_ringing", "8 kHz with 10 Hz second-order coupling: the ringing correction is on",
     "lowrate", {}, 2.0, 5),
    ("swapped_inverted_32k", "channels swapped, both inverted, 15 Hz second order at 32 kHz",
     "mp3_32k", {"swap": 1, "invert_left": 1, "invert_right": 1}, 1.5, 6),
    ("drop_and_silence_22k", "a dropped run of samples and a 0.3 s pulled cable at 22.05 kHz",
     "usb", {"sample_rate": 22050, "encoding": "PCM_16", "silence_at_s": 1.4, "silence_s": 0.3,
             "drop_rate_per_min": 60, "run_min_samples": 60, "run_max_samples": 120}, 2.5, 7),
]


def main() -> None:
    out = HERE / KIND
    out.mkdir(exist_ok=True)
    for name, description, profile, overrides, duration_s, seed in CASES:
        wav = out / f"{name}.wav"
        simulate_to_wav(wav, None, motion="static", profile=profile, duration_s=duration_s,
                        seed=seed, overrides=overrides)
        result = decode_file(wav)
        r = result.report
        c = r["coupling"]
        vector = {
            "kind": KIND,
            "name": name,
            "description": f"{description} ({profile} profile, {duration_s} s, seed {seed}).",
            "generator": "shared/vectors/generate_demux.py",
            "input": {"file": f"{KIND}/{name}.wav"},
            "expected": {
                "frames": len(result),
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
