"""The decoder's tuning constants, read from shared/decoder.json (issue 10 item 4).

Both twins read the same file (TypeScript: web/src/dsp/tuning.ts), as they read signal.json, so a
constant cannot drift between them. ``tuning("edges", "edge_span")`` is its value; the JSON holds
its unit and why it has that value.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

from accmocap.signal import _find_signal_json


@cache
def _table() -> dict:
    path: Path = _find_signal_json().parent / "decoder.json"
    return json.loads(path.read_text())


def tuning(group: str, name: str) -> float:
    """The value of one constant of shared/decoder.json."""
    return _table()[group][name]["value"]
