"""Opening a recording: soundfile, with every way a file can be wrong worded for a person."""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import Self

import numpy as np
import soundfile as sf

from accmocap.decode.errors import DecodeError


def declared_data_bytes(path: str | Path) -> tuple[int | None, int | None]:
    """(declared size of the RIFF 'data' chunk, bytes actually present after its header).

    libsndfile reads what a cut file holds without saying it was cut; the header says how much
    there should have been. (None, None) when the file is not plain RIFF/WAVE.
    """
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        head = fh.read(12)
        if len(head) < 12 or head[:4] != b"RIFF" or head[8:12] != b"WAVE":
            return None, None
        pos = 12
        while pos + 8 <= size:
            fh.seek(pos)
            hdr = fh.read(8)
            if len(hdr) < 8:
                break
            cid, clen = hdr[:4], struct.unpack("<I", hdr[4:])[0]
            if cid == b"data":
                return clen, size - (pos + 8)
            pos += 8 + clen + (clen & 1)
    return None, None


class Recording:
    """A stereo WAV opened for block reading; ``truncated`` says the file was cut short."""

    def __init__(self, path: str | Path) -> None:
        path = Path(path)
        if not path.exists():
            raise DecodeError(f"no such file: {path}")
        if path.is_dir():
            raise DecodeError(f"{path} is a folder, not a WAV file")
        if path.stat().st_size == 0:
            raise DecodeError(f"{path.name} is empty (0 bytes): was the recording saved?")
        try:
            self._sf = sf.SoundFile(str(path))
        except (sf.LibsndfileError, RuntimeError, TypeError) as exc:
            detail = str(exc).split(":")[-1].strip() or "unreadable"
            raise DecodeError(
                f"{path.name} is not an audio file this decoder can read ({detail}): "
                "save or export it as a 16-bit or 24-bit PCM WAV"
            ) from None
        if self._sf.channels == 1:
            self._sf.close()
            raise DecodeError(
                f"{path.name} is mono: the board needs a stereo recording (left: the "
                "multiplexer, right: the sync); set the recorder to stereo line-in"
            )
        if self._sf.channels > 2:
            ch = self._sf.channels
            self._sf.close()
            raise DecodeError(
                f"{path.name} has {ch} channels: the board records two (left: the "
                "multiplexer, right: the sync); export just those two as a stereo WAV"
            )
        if self._sf.frames == 0:
            self._sf.close()
            raise DecodeError(f"{path.name} holds no audio samples: was the recording saved?")
        declared, present = declared_data_bytes(path)
        frame_bytes = max(1, self._sf.channels * _sample_bytes(self._sf.subtype))
        self.truncated = bool(
            declared is not None
            and present is not None
            and declared not in (0, 0xFFFFFFFF)
            and present + frame_bytes <= declared
        )
        self.name = path.name
        # only float files can hold NaN or infinity (PCM cannot): check just those
        self._float = self._sf.subtype in ("FLOAT", "DOUBLE")

    def _check_finite(self, chunk: np.ndarray, start_frame: int) -> np.ndarray:
        """A NaN or an infinity would spread through every filter of the decoder: refuse the
        file at the first one, saying where it is."""
        if self._float:
            bad = ~np.isfinite(chunk).all(axis=1)
            if bad.any():
                t_s = (start_frame + int(np.argmax(bad))) / self._sf.samplerate
                raise DecodeError(
                    f"{self.name} holds a NaN or infinite sample at {t_s:.3f} s (a float WAV "
                    "written wrongly by some tool): export it again as a 16- or 24-bit PCM WAV"
                )
        return chunk

    @property
    def samplerate(self) -> int:
        return self._sf.samplerate

    @property
    def frames(self) -> int:
        return self._sf.frames

    def seek(self, frame: int) -> None:
        self._sf.seek(frame)

    def read(self, frames: int) -> np.ndarray:
        start = self._sf.tell()
        return self._check_finite(self._sf.read(frames, dtype="float32", always_2d=True), start)

    @property
    def pcm16(self) -> bool:
        """16-bit PCM: its samples can be read as stored (int16), without a conversion pass."""
        return self._sf.subtype == "PCM_16"

    def chunks(self, frames: int, as_stored: bool = False) -> Iterator[np.ndarray]:
        """(frames, channels) float32 blocks from here to the end, each read into an array of its
        own (soundfile's blocks() reads into one buffer and copies every block out of it).
        ``as_stored``: a 16-bit file's blocks as int16 (to_float32 gives the float32 ones)."""
        int16 = as_stored and self.pcm16
        while True:
            chunk = (
                self._sf.read(frames, dtype="int16", always_2d=True) if int16 else self.read(frames)
            )
            if chunk.shape[0] == 0:
                return
            yield chunk

    def close(self) -> None:
        self._sf.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def to_float32(block: np.ndarray) -> np.ndarray:
    """A block as libsndfile reads it in float32: int16 samples times 2^-15 (exact)."""
    if block.dtype == np.int16:
        return block.astype(np.float32) * np.float32(1.0 / 32768.0)
    return block


def _sample_bytes(subtype: str) -> int:
    return {
        "PCM_U8": 1,
        "PCM_S8": 1,
        "PCM_16": 2,
        "PCM_24": 3,
        "PCM_32": 4,
        "FLOAT": 4,
        "DOUBLE": 8,
    }.get(subtype, 2)


def open_wav(path: str | Path) -> Recording:
    return Recording(path)
