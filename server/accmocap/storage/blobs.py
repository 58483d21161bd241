"""Blobs behind a small interface: the audio, the decoded frames. A local folder for now.

Keys are relative paths like ``recordings/<id>/audio.wav``. An S3-compatible store would
implement the same methods (``local_path`` would download to a temporary file).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO, Protocol


class BlobStore(Protocol):
    def open_append(self, key: str) -> BinaryIO: ...
    def open_read(self, key: str) -> BinaryIO: ...
    def size(self, key: str) -> int | None: ...
    def put_file(self, key: str, source: Path) -> None: ...
    def move(self, src_key: str, dst_key: str) -> None: ...
    def delete(self, key: str) -> None: ...
    def local_path(self, key: str) -> Path: ...


class LocalBlobStore:
    """Files under one folder; writes go through a temporary name and an atomic rename."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root).resolve()
        self.root.mkdir(parents=True, exist_ok=True)

    def _path(self, key: str) -> Path:
        path = (self.root / key).resolve()
        if self.root not in path.parents:
            raise ValueError(f"blob key outside the store: {key!r}")
        return path

    def open_append(self, key: str) -> BinaryIO:
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        return open(path, "ab")

    def open_read(self, key: str) -> BinaryIO:
        return open(self._path(key), "rb")

    def size(self, key: str) -> int | None:
        try:
            return self._path(key).stat().st_size
        except FileNotFoundError:
            return None

    def put_file(self, key: str, source: Path) -> None:
        with self.writing(key) as tmp:
            shutil.copyfile(source, tmp)

    def move(self, src_key: str, dst_key: str) -> None:
        dst = self._path(dst_key)
        dst.parent.mkdir(parents=True, exist_ok=True)
        os.replace(self._path(src_key), dst)

    def delete(self, key: str) -> None:
        self._path(key).unlink(missing_ok=True)

    def local_path(self, key: str) -> Path:
        return self._path(key)

    @contextmanager
    def writing(self, key: str) -> Iterator[Path]:
        """A temporary path to write; it becomes ``key`` atomically when the block succeeds."""
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        # a name of its own: two writers of one key never share a half-written file
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
        tmp = Path(name)
        try:
            yield tmp
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)


def audio_key(recording_id: str) -> str:
    return f"recordings/{recording_id}/audio"


def frames_csv_key(recording_id: str) -> str:
    return f"recordings/{recording_id}/frames.csv"


def frames_npz_key(recording_id: str) -> str:
    return f"recordings/{recording_id}/frames.npz"


def upload_key(upload_id: str) -> str:
    return f"uploads/{upload_id}"
