"""The CLI's commands, one module each (accmocap.cli lists them)."""

from __future__ import annotations

import os


def one_blas_thread() -> None:
    """Before numpy is imported: its BLAS in one thread, unless the user chose otherwise. The
    decoder's only BLAS calls are dot products over a few seconds of audio, which OpenBLAS splits
    over threads that, on a busy machine, wait for a core (0.06-0.15 s of every decode instead of
    2 ms: issue 9 item 8)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
