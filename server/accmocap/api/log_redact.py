"""Keep capabilities out of the logs: access-log lines show /s/<redacted> and /w/<redacted>."""

from __future__ import annotations

import logging
import re

_TOKEN_IN_PATH = re.compile(r"(/[sw]/)(?!%[sdr])[^/?#\s\"]+")  # not a %s of a format


def redact(text: str) -> str:
    return _TOKEN_IN_PATH.sub(r"\1<redacted>", text)


class RedactTokens(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.args, tuple):
            record.args = tuple(redact(a) if isinstance(a, str) else a for a in record.args)
        if isinstance(record.msg, str):
            record.msg = redact(record.msg)
        return True


def install() -> None:
    # a logger's filters do not see its children's records: name each one that logs paths
    for name in ("uvicorn.access", "uvicorn.error", "accmocap", "accmocap.api"):
        logger = logging.getLogger(name)
        if not any(isinstance(f, RedactTokens) for f in logger.filters):
            logger.addFilter(RedactTokens())
