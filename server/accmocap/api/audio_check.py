"""The header check an upload passes before a decode job is made (soundfile reads it).

Live capture and recorders that lost power leave a WAV whose size fields are zero or
0xFFFFFFFF (unknown when the header was written); ``repair_wav_sizes`` sets them to what the
file really holds, so every reader agrees on the length.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import soundfile as sf

from accmocap.errors import UserError
from accmocap.signal import SIGNAL

MIN_SAMPLE_RATE_HZ = 8000  # DESIGN.md section 1: the lowest rate met; a slot is ~8 samples
# The highest rate a sound card records. A header claiming more is refused before a decode job
# is made: the decoder's buffers grow with the rate, so a 20 MHz header would cost gigabytes.
MAX_SAMPLE_RATE_HZ = 384_000


@dataclass(frozen=True)
class AudioInfo:
    sample_rate_hz: int
    channels: int
    frames: int  # samples per channel
    format: str  # "WAV", "FLAC", ...
    subtype: str  # "PCM_16", "FLOAT", ...

    @property
    def duration_s(self) -> float:
        return self.frames / self.sample_rate_hz if self.sample_rate_hz else 0.0


def repair_wav_sizes(path: Path) -> bool:
    """Fix a RIFF/WAVE file whose last chunk is ``data`` with a size of 0 or past the end of
    the file; True when the header was rewritten."""
    size = path.stat().st_size
    if size < 12:
        return False
    with open(path, "r+b") as fh:
        head = fh.read(12)
        if head[:4] != b"RIFF" or head[8:12] != b"WAVE":
            return False
        pos = 12
        block_align = 0
        while pos + 8 <= size:
            fh.seek(pos)
            chunk_id, chunk_size = struct.unpack("<4sI", fh.read(8))
            if chunk_id == b"fmt " and chunk_size >= 16:
                fmt = fh.read(16)
                if len(fmt) < 16:
                    return False  # a cut-off header: soundfile will say so
                block_align = struct.unpack("<H", fmt[12:14])[0]
            if chunk_id == b"data":
                available = size - pos - 8
                if chunk_size != 0 and chunk_size <= available:
                    return False
                if block_align > 0:
                    available -= available % block_align
                fh.seek(pos + 4)
                fh.write(struct.pack("<I", min(available, 0xFFFFFFFF)))
                fh.seek(4)
                fh.write(struct.pack("<I", min(size - 8, 0xFFFFFFFF)))
                return True
            pos += 8 + chunk_size + (chunk_size & 1)
    return False


def check_audio(path: Path) -> AudioInfo:
    """The recording's format, or a UserError saying what is wrong with it."""
    if path.stat().st_size == 0:
        raise UserError("the upload is empty: send the WAV file itself as the request body")
    repair_wav_sizes(path)
    try:
        info = sf.info(str(path))
    except (sf.LibsndfileError, RuntimeError, TypeError, ValueError) as exc:
        reason = str(exc).split(":", 1)[-1].strip().rstrip(".") or "unreadable"
        with open(path, "rb") as fh:
            magic = fh.read(4)
        if magic in (b"RIFF", b"RF64", b"RIFX"):
            raise UserError(
                f"the WAV header is damaged or cut short ({reason}): upload the file again, "
                "or copy it from the recorder again"
            ) from exc
        raise UserError(
            f"this is not a sound file the server can read ({reason}): upload the WAV exactly "
            "as the recorder wrote it"
        ) from exc
    needed = max(SIGNAL.data_channel, SIGNAL.sync_channel) + 1
    if info.channels != needed:
        raise UserError(
            f"the recording has {info.channels} channel(s), the board needs a stereo WAV "
            "(left: the multiplexer, right: the sync): record in stereo"
        )
    if info.samplerate < MIN_SAMPLE_RATE_HZ:
        raise UserError(
            f"the sample rate is {info.samplerate} Hz, the board's signal needs at least "
            f"{MIN_SAMPLE_RATE_HZ} Hz: record at 44.1 or 48 kHz"
        )
    if info.samplerate > MAX_SAMPLE_RATE_HZ:
        raise UserError(
            f"the header says {info.samplerate} Hz, more than any sound card records "
            f"({MAX_SAMPLE_RATE_HZ} Hz at most): the header is damaged, or the file is not a "
            "recording; record at 44.1 or 48 kHz"
        )
    if info.frames <= 0:
        raise UserError(
            "the recording holds no audio samples (the header is there, the data is not): "
            "was the recording stopped at once, or the upload cut short?"
        )
    return AudioInfo(
        sample_rate_hz=int(info.samplerate),
        channels=int(info.channels),
        frames=int(info.frames),
        format=str(info.format),
        subtype=str(info.subtype),
    )
