"""`accmocap upload`: send WAVs to a server's workspace to be decoded there."""

from __future__ import annotations

import argparse
import sys
import urllib.parse
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from accmocap.commands.progress import progress_bar

HELP = "upload WAV recordings to a running server (into your workspace there)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("wavs", nargs="+", type=Path, help="recordings to upload")
    parser.add_argument(
        "--server", default="http://127.0.0.1:8000", help="the server (default %(default)s)"
    )
    parser.add_argument(
        "--workspace",
        default=None,
        help="a workspace link someone shared (http://host:8000/w/<token>); it is kept, so "
        "later uploads go there too. Without it: the one kept for --server, or a new one",
    )
    parser.add_argument("--sensors", default=None, help="serials at s1..s5, comma-separated")
    parser.add_argument(
        "--board",
        default=None,
        help="the id of the workspace's board it was recorded with (GET .../boards): the "
        "recording knows its serials from it and is decoded with the board's profile",
    )


class _Counted:
    """A file as urllib reads it to send it, telling the progress bar how far it got."""

    def __init__(self, fh: BinaryIO, size: int, progress: Callable[[float], None]) -> None:
        self.fh, self.size, self.progress, self.sent = fh, max(size, 1), progress, 0

    def read(self, n: int = -1) -> bytes:
        chunk = self.fh.read(n)
        self.sent += len(chunk)
        self.progress(self.sent / self.size)
        return chunk


def run(args: argparse.Namespace) -> int:
    from accmocap.commands.workspace_link import request, resolve
    from accmocap.errors import UserError

    for wav in args.wavs:
        if not wav.is_file():
            raise UserError(f"no such file: {wav}")
    server, token, made = resolve(args.server, args.workspace)
    if made:
        print(
            f"made a workspace on {server}; open it in the browser (and share it with your "
            f"team) at {server}/w/{token}",
            file=sys.stderr,
        )
    # what the server would refuse once the file is under way, asked first (the workspace by
    # resolve): it answers an upload it refuses before reading the body, and the reset
    # connection would then read as an unreachable server
    if args.board:
        request("GET", f"{server}/api/w/{token}/boards/{urllib.parse.quote(args.board, safe='')}")
    for wav in args.wavs:
        query = {
            "name": wav.name,
            **({"sensors": args.sensors} if args.sensors else {}),
            **({"board": args.board} if args.board else {}),
        }
        url = f"{server}/api/w/{token}/recordings?{urllib.parse.urlencode(query)}"
        size = wav.stat().st_size
        with (
            open(wav, "rb") as fh,  # streamed: urllib sends the file as it reads it
            progress_bar(f"uploading {wav.name}") as progress,  # an hour's take is 230 MB
        ):
            body = _Counted(fh, size, progress)
            headers = {"Content-Type": "audio/wav", "Content-Length": str(size)}
            rec = request("POST", url, body, **headers)
        print(f"{wav.name}: recording {rec['id']}, {rec['status']}")
    print(f"workspace: {server}/w/{token}", file=sys.stderr)
    return 0
