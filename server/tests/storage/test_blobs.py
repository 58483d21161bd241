"""The local blob store: appends, atomic writes, and no key escapes its folder."""

from __future__ import annotations

import pytest
from accmocap.storage.blobs import LocalBlobStore


def test_append_size_move_delete(tmp_path):
    blobs = LocalBlobStore(tmp_path / "blobs")
    with blobs.open_append("uploads/a") as fh:
        fh.write(b"abc")
    with blobs.open_append("uploads/a") as fh:
        fh.write(b"def")
    assert blobs.size("uploads/a") == 6
    blobs.move("uploads/a", "recordings/r/audio")
    assert blobs.size("uploads/a") is None
    with blobs.open_read("recordings/r/audio") as fh:
        assert fh.read() == b"abcdef"
    blobs.delete("recordings/r/audio")
    assert blobs.size("recordings/r/audio") is None


def test_writing_is_atomic(tmp_path):
    blobs = LocalBlobStore(tmp_path)
    with pytest.raises(RuntimeError), blobs.writing("x/frames.csv") as tmp:
        tmp.write_text("half")
        raise RuntimeError("crash mid-write")
    assert blobs.size("x/frames.csv") is None
    with blobs.writing("x/frames.csv") as tmp:
        tmp.write_text("whole")
    assert blobs.local_path("x/frames.csv").read_text() == "whole"


@pytest.mark.parametrize("key", ["../escape", "a/../../escape", "/etc/passwd"])
def test_keys_stay_inside_the_store(tmp_path, key):
    blobs = LocalBlobStore(tmp_path / "blobs")
    with pytest.raises(ValueError):
        blobs.local_path(key)
