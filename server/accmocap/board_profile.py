"""Board profiles: the voltages of one build of the board (shared/boards, DESIGN.md section 1).

The signal contract (signal.py) is true of every build; voltages, sensitivities and where the
reference sits are facts about one unit. A profile is optional everywhere: without one the
decoder finds the cycle's start edge from the signal alone and takes the data channel's polarity
from the sync's; with one it can decide that polarity from the board (the reference above or
below the sensors' zero g) and decode a recording too still to tell the start edge otherwise.
The schema is shared/boards/board.schema.json; the project's own board is accmocap-v1.json, the
simulator's default.
"""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from accmocap.errors import UserError
from accmocap.signal import _find_signal_json

# A reference this close to zero g (in g) cannot tell the data channel's polarity.
POLARITY_MIN_OFFSET_G = 0.25


class BoardProfile(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    schema_ref: str | None = Field(default=None, alias="$schema", exclude=True)
    name: str = Field(min_length=1, max_length=80)
    description: str = Field(default="", max_length=2000)
    supply_volts: float = Field(gt=0, le=24)  # V; the sync swings from 0 V to this
    zero_g_volts: float | None = Field(default=None, gt=0)  # V; None: half the supply
    reference_volts: float = Field(gt=0)  # V, slot 15
    sensor_volts_per_g: float = Field(gt=0, le=10)  # V/g

    @model_validator(mode="after")
    def _inside_supply(self) -> BoardProfile:
        if not self.reference_volts < self.supply_volts:
            raise ValueError("reference_volts must lie between 0 V and supply_volts")
        if self.zero_g_volts is not None and not self.zero_g_volts < self.supply_volts:
            raise ValueError("zero_g_volts must lie between 0 V and supply_volts")
        return self

    @property
    def zero_g(self) -> float:
        """V, a sensor axis at 0 g (ratiometric sensors: half the supply)."""
        return self.zero_g_volts if self.zero_g_volts is not None else self.supply_volts / 2

    @property
    def reference_offset_g(self) -> float:
        """g, how far the sensors' zero g sits above the reference (negative: below)."""
        return (self.zero_g - self.reference_volts) / self.sensor_volts_per_g

    @property
    def tells_polarity(self) -> bool:
        """Whether the reference sits far enough from zero g to tell the data polarity."""
        return abs(self.reference_offset_g) >= POLARITY_MIN_OFFSET_G

    def to_dict(self) -> dict:
        return self.model_dump(exclude_none=True)


def boards_dir() -> Path:
    return _find_signal_json().parent / "boards"


def default_board() -> BoardProfile:
    """The project's own board (shared/boards/accmocap-v1.json), the simulator's default."""
    return BoardProfile.model_validate_json((boards_dir() / "accmocap-v1.json").read_text())


def board_from_dict(data: object, where: str = "the board profile") -> BoardProfile:
    try:
        return BoardProfile.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        field = ".".join(str(p) for p in first["loc"]) or "the profile"
        raise UserError(
            f"{where} is not a valid board profile ({field}: {first['msg']}); see "
            "shared/boards/board.schema.json and accmocap-v1.json for an example"
        ) from None


def load_board(path: Path) -> BoardProfile:
    """The BoardProfile in a board JSON, or a UserError saying what is wrong with it."""
    if not path.exists():
        raise UserError(
            f"no such board profile: {path} (copy shared/boards/accmocap-v1.json and edit it)"
        )
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"{path} is not JSON ({exc}): give a board profile JSON") from None
    return board_from_dict(data, str(path))
