"""Writes the `wav.read` vectors: tiny WAV files written with soundfile, and beside each a JSON
whose expected values are soundfile's float64 reading of it.

Run from the repository root: `.venv/bin/python shared/vectors/generate_wav.py`.
Deterministic (seeded), so re-running it changes nothing unless soundfile's output changed.
"""

from __future__ import annotations

import io
import json
import re
import struct
from pathlib import Path

import numpy as np
import soundfile as sf

KIND = "wav.read"
HERE = Path(__file__).resolve().parent
OUT = HERE / KIND
# Full-scale units. The TS reader returns Float32Array: a 32-bit integer or a float64 sample
# rounds to within 2^-24 (6e-8) of soundfile's float64 value.
TOLERANCE = {"abs": 1e-7}


def board_like(frames: int, channels: int, rng: np.random.Generator) -> np.ndarray:
    """A staircase on channel 0 and a square wave on channel 1, like the board (DESIGN.md §1),
    with the full-scale extremes in the first frames so every reader's edge cases are met."""
    slot = np.arange(frames) // 2
    data = np.empty((frames, channels))
    data[:, 0] = rng.uniform(-0.9, 0.9, size=slot.max() + 1)[slot]
    if channels > 1:
        data[:, 1] = np.where((np.arange(frames) // 8) % 2 == 0, -0.5, 0.5)
    data[:4, 0] = [-1.0, 1.0, 0.0, -0.0]
    return data


def as_int(data: np.ndarray, bits: int) -> np.ndarray:
    """Float full scale -> integers in the top `bits` of an int32, as libsndfile stores them."""
    top = 2 ** (bits - 1)
    q = np.clip(np.round(data * top), -top, top - 1).astype(np.int64)
    return (q << (32 - bits)).astype(np.int32)


def insert_list_chunk(wav: bytes) -> bytes:
    """Puts an odd-sized LIST chunk (plus its pad byte) before the data chunk, as recorders do."""
    at = wav.index(b"data")
    body = b"INFOISFT\x05\x00\x00\x00test\x00"  # 17 bytes: odd, so padded to 18
    chunk = b"LIST" + struct.pack("<I", len(body)) + body + b"\x00"
    out = wav[:at] + chunk + wav[at:]
    return out[:4] + struct.pack("<I", len(out) - 8) + out[8:]


def write_vector(name: str, description: str, wav: bytes) -> None:
    OUT.mkdir(exist_ok=True)
    (OUT / f"{name}.wav").write_bytes(wav)
    data, rate = sf.read(io.BytesIO(wav), dtype="float64", always_2d=True)
    vector = {
        "kind": KIND,
        "name": name,
        "description": description,
        "generator": "shared/vectors/generate_wav.py",
        "input": {"file": f"{KIND}/{name}.wav"},
        "expected": {
            "sample_rate_hz": int(rate),
            "channels": int(data.shape[1]),
            "frames": int(data.shape[0]),
            "data": [[float(v) for v in data[:, c]] for c in range(data.shape[1])],
        },
        "tolerance": TOLERANCE,
    }
    text = json.dumps(vector, indent=2, allow_nan=False, ensure_ascii=False)
    text = re.sub(r"\[\s+([^\[\]{}]*?)\s+\]", lambda m: "[" + re.sub(r"\s+", " ", m[1]) + "]", text)
    (OUT / f"{name}.json").write_text(text + "\n")


def encode(data: np.ndarray, rate: int, subtype: str, container: str = "WAV") -> bytes:
    buf = io.BytesIO()
    sf.write(buf, data, rate, subtype=subtype, format=container)
    return buf.getvalue()


def main() -> None:
    rng = np.random.default_rng(20062)
    stereo = board_like(48, 2, rng)
    mono = board_like(33, 1, rng)  # odd frame count: odd-sized data chunks at 8 and 24 bit

    cases = [
        ("pcm16_stereo", "16-bit PCM, stereo, 48 kHz.", stereo, 48000, "PCM_16", "WAV", as_int(stereo, 16)),
        ("pcm16_mono", "16-bit PCM, mono, 44.1 kHz.", mono, 44100, "PCM_16", "WAV", as_int(mono, 16)),
        ("pcm24_stereo", "24-bit PCM, stereo, 96 kHz.", stereo, 96000, "PCM_24", "WAV", as_int(stereo, 24)),
        ("pcm24_mono", "24-bit PCM, mono, odd-sized data chunk.", mono, 8000, "PCM_24", "WAV", as_int(mono, 24)),
        ("pcm32_stereo", "32-bit integer PCM, stereo.", stereo, 32000, "PCM_32", "WAV", as_int(stereo, 32)),
        ("pcm8_mono", "8-bit unsigned PCM, mono, odd-sized data chunk.", mono, 8000, "PCM_U8", "WAV", as_int(mono, 8)),
        ("pcm8_stereo", "8-bit unsigned PCM, stereo, 22.05 kHz.", stereo, 22050, "PCM_U8", "WAV", as_int(stereo, 8)),
        ("float32_stereo", "32-bit IEEE float, stereo, values beyond ±1 kept.", stereo * 1.25, 44100, "FLOAT", "WAV", None),
        ("float64_mono", "64-bit IEEE float, mono.", mono, 48000, "DOUBLE", "WAV", None),
        ("extensible_pcm24_stereo", "WAVE_FORMAT_EXTENSIBLE, 24-bit PCM, stereo (with a fact chunk).", stereo, 48000, "PCM_24", "WAVEX", as_int(stereo, 24)),
        ("extensible_float32_mono", "WAVE_FORMAT_EXTENSIBLE, 32-bit float, mono.", mono, 44100, "FLOAT", "WAVEX", None),
    ]  # fmt: skip
    for name, description, data, rate, subtype, container, ints in cases:
        write_vector(
            name, description, encode(ints if ints is not None else data, rate, subtype, container)
        )

    wav = insert_list_chunk(encode(as_int(stereo, 16), 48000, "PCM_16"))
    write_vector(
        "pcm16_stereo_list_chunk",
        "16-bit PCM, stereo, with an odd-sized LIST chunk (and its pad byte) before the audio.",
        wav,
    )


if __name__ == "__main__":
    main()
