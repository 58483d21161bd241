"""Field types shared by the API's models and the session document: text without control
characters, sensor serials, the board's five sensor positions (DESIGN.md section 1)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

SENSOR_POSITIONS = ("s1", "s2", "s3", "s4", "s5")
Position = Literal["s1", "s2", "s3", "s4", "s5"]


def no_control_chars(text: str) -> str:
    """Refuse control characters (NUL above all: PostgreSQL cannot store it in text)."""
    if any(ord(c) < 32 and c != "\t" or ord(c) == 127 for c in text):
        raise ValueError("control characters (such as NUL) are not allowed here")
    return text


def no_control_chars_but_lines(text: str) -> str:
    """As no_control_chars, but a line break is allowed (a comment has paragraphs)."""
    if any(ord(c) < 32 and c not in "\t\n\r" or ord(c) == 127 for c in text):
        raise ValueError("control characters (such as NUL) are not allowed here")
    return text


def check_serial(text: str) -> str:
    text = no_control_chars(text)
    if not text.strip():
        raise ValueError("a sensor serial cannot be blank")
    return text


SerialStr = Annotated[str, Field(max_length=64), AfterValidator(check_serial)]
CleanStr = Annotated[str, AfterValidator(no_control_chars)]


class SensorMap(BaseModel):
    """Which physical sensor (by serial) sits at each of the five positions s1..s5."""

    model_config = ConfigDict(extra="forbid")
    s1: SerialStr | None = None
    s2: SerialStr | None = None
    s3: SerialStr | None = None
    s4: SerialStr | None = None
    s5: SerialStr | None = None
