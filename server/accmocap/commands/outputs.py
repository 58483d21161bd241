"""The files a command writes, checked before the work and written whole or not at all.

``Outputs`` is a ``with`` block. ``add`` checks one output as soon as the command knows it
(not a folder, not one of the inputs, not another output) and creates the temporary file it is
written through, beside it: so a folder that is missing, read-only or not ours is one sentence
before a long decode, not after it. On leaving the block cleanly every temporary file is
renamed onto its output; on any error they are all removed, so nothing is half written.
An ``OSError`` from writing them becomes one sentence naming the output and what to do.
"""

from __future__ import annotations

import errno
import os
import secrets
from collections.abc import Iterable
from pathlib import Path
from typing import Self

from accmocap.errors import UserError


def write_error(exc: OSError, path: Path) -> UserError:
    """One sentence for an OSError met writing ``path`` (an output), by what the system said."""
    folder = path.parent if str(path.parent) else Path(".")
    code = exc.errno
    if code in (errno.ENOSPC, errno.EDQUOT):
        return UserError(
            f"no space left on the disk for {path}: free some space or write it to another "
            "disk; nothing was written"
        )
    if code == errno.EFBIG:
        return UserError(
            f"{path} grew larger than this file system (or your file size limit) allows: "
            "write it to another disk; nothing was written"
        )
    if code in (errno.EACCES, errno.EPERM):
        return UserError(
            f"cannot write {path}: permission denied in the folder {folder}; choose a folder "
            "you can write to"
        )
    if code == errno.EROFS:
        return UserError(f"cannot write {path}: {folder} is read-only; choose another folder")
    if code == errno.ENOENT:
        return UserError(
            f"cannot write {path}: the folder {folder} does not exist; make it first "
            f"(mkdir -p {folder}) or choose another"
        )
    if code == errno.ENOTDIR:
        return UserError(f"cannot write {path}: {folder} is not a folder; choose another path")
    if code == errno.EISDIR:
        return UserError(f"{path} is a folder: give a file name")
    if code == errno.ENAMETOOLONG:
        return UserError(f"cannot write {path}: the name is too long; choose a shorter one")
    return UserError(f"cannot write {path} ({exc.strerror or exc}); nothing was written")


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet): then they are not the same file
        return False


class Outputs:
    """The outputs of one command run; see the module's docstring."""

    def __init__(self, inputs: Iterable[Path | None] = ()) -> None:
        self.inputs = [p for p in inputs if p is not None]
        self.staged: list[tuple[str, Path, Path]] = []  # (option, output, its temporary file)

    def add(
        self, option: str, path: Path | None, example: str, may_replace: Path | None = None
    ) -> Path | None:
        """Checks the output ``path`` given as ``option`` (e.g. "-o", an example name such as
        "frames.csv" for the sentences) and returns the temporary file to write instead, made
        now; None for an output not asked for. ``may_replace``: the one input it may be (a
        document updated in place)."""
        if path is None:
            return None
        if path.is_dir():
            raise UserError(f"{option} {path} is a folder: give a file name such as {example}")
        for source in self.inputs:
            if _same_file(path, source) and not (may_replace and _same_file(path, may_replace)):
                raise UserError(
                    f"{option} {path} is also an input of this command: write the output to "
                    f"another file, such as {example}"
                )
        for other, out, _ in self.staged:
            if out == path or _same_file(out, path) or out.resolve() == path.resolve():
                raise UserError(f"{other} and {option} name the same file {path}: give two names")
        if path.exists() and not path.is_file():
            return path  # a device or a pipe (-o /dev/stdout): written as it goes, not renamed
        # through a link, the file it points to is replaced (not the link by a file)
        target = path.resolve() if path.is_symlink() else path
        tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.part")
        try:  # the real test of the folder: exists, is one, and takes a file from us
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except OSError as exc:
            raise write_error(exc, path) from None
        self.staged.append((option, target, tmp))
        return tmp

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: object
    ) -> None:
        if kind is None:
            try:
                for _, out, tmp in self.staged:
                    os.replace(tmp, out)
            except OSError as error:
                self._remove()
                raise write_error(error, out) from None
            return
        self._remove()
        if isinstance(exc, OSError):
            out = self._output_of(exc)
            if out is not None:
                raise write_error(exc, out) from None

    def _remove(self) -> None:
        for _, _, tmp in self.staged:
            tmp.unlink(missing_ok=True)

    def _output_of(self, exc: OSError) -> Path | None:
        """The output an OSError came from: the one whose temporary file it names; a write
        error names no file (a full disk), and is the outputs' when it is such an error."""
        for _, out, tmp in self.staged:
            if exc.filename is not None and str(exc.filename) == str(tmp):
                return out
        if exc.filename is None and self.staged and exc.errno in _WRITE_ERRORS:
            return self.staged[0][1]
        return None


_WRITE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS}
