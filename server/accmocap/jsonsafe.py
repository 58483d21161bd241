"""The one JSON sanitiser: what goes into the database as JSON, and what comes in from outside.

- ``to_json(value)``: plain JSON types for storage (numpy scalars and arrays become numbers
  and lists, NaN and infinity become null: PostgreSQL's json type refuses them).
- ``check_input(value)``: a ValueError for what a request must not bring (a lone surrogate
  cannot be encoded as UTF-8, so it would be stored and then break every read; nesting past
  ``MAX_DEPTH`` levels), walked without recursion.
"""

from __future__ import annotations

import math
from typing import Any

MAX_DEPTH = 64  # levels of arrays/objects in a request body (a session document needs ~8)


def to_json(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if hasattr(value, "tolist") and hasattr(value, "dtype"):  # numpy arrays and scalars
        return to_json(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _check_text(text: str, where: str) -> None:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise ValueError(
            f"{where or 'the body'} holds a lone UTF-16 surrogate (such as \\ud800), which is "
            "not text: send valid Unicode"
        ) from None


def check_input(value: Any, max_depth: int = MAX_DEPTH) -> None:
    stack: list[tuple[Any, int, str]] = [(value, 1, "")]
    while stack:
        item, depth, where = stack.pop()
        if isinstance(item, str):
            _check_text(item, where)
        elif isinstance(item, (dict, list)):
            if depth > max_depth:
                raise ValueError(
                    f"the JSON is nested more than {max_depth} levels deep: flatten it"
                )
            if isinstance(item, dict):
                for k, v in item.items():
                    _check_text(k, where)
                    stack.append((v, depth + 1, f"{where}.{k[:40]}" if where else k[:40]))
            else:
                stack.extend((v, depth + 1, f"{where}[{i}]") for i, v in enumerate(item))
