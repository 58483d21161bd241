"""A progress bar on a terminal (tqdm), silence elsewhere: a callback taking a fraction 0..1."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager


@contextmanager
def progress_bar(label: str, quiet: bool = False) -> Iterator[Callable[[float], None]]:
    if quiet or not sys.stderr.isatty():
        yield lambda fraction: None
        return
    from tqdm import tqdm  # only for a terminal: its import is 20 ms of a quiet decode

    bar = tqdm(
        total=1000,
        desc=label,
        leave=False,
        file=sys.stderr,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed} elapsed, {remaining} to go",
    )

    def update(fraction: float) -> None:
        bar.update(max(0, int(fraction * 1000) - bar.n))

    try:
        yield update
    finally:
        bar.close()
