"""The board's signal contract, read from shared/signal.json (DESIGN.md section 1).

Every module takes its constants from here; none repeats them. A build's voltages are not part
of the contract: they are an optional board profile (accmocap.board_profile, shared/boards).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path


def _find_signal_json() -> Path:
    env = os.environ.get("ACCMOCAP_SIGNAL_JSON")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "shared" / "signal.json"
        if candidate.is_file():
            return candidate
    packaged = here.parent / "signal.json"
    return packaged


@dataclass(frozen=True)
class SignalContract:
    slots_per_cycle: int
    reference_slot: int
    sensors: int
    slot_sensor: tuple[int, ...]  # slot -> sensor index, for the 15 data slots
    slot_axis: tuple[int, ...]  # slot -> axis index (0 x, 1 y, 2 z)
    data_channel: int
    sync_channel: int
    sync_low_slots: tuple[int, int]  # inclusive
    nominal_cycle_hz: float  # Hz
    cycle_hz_tolerance: float  # fraction of nominal
    frame_columns: tuple[str, ...]
    flags: dict[str, int]

    @property
    def data_slots(self) -> int:
        return len(self.slot_sensor)

    @property
    def sync_high_from_slot(self) -> int:
        return self.sync_low_slots[1] + 1


def load_contract(path: Path | None = None) -> SignalContract:
    raw = json.loads((path or _find_signal_json()).read_text())
    slot_map = sorted(raw["slot_map"], key=lambda s: s["slot"])
    return SignalContract(
        slots_per_cycle=int(raw["slots_per_cycle"]),
        reference_slot=int(raw["reference_slot"]),
        sensors=int(raw["sensors"]),
        slot_sensor=tuple(int(s["sensor"]) for s in slot_map),
        slot_axis=tuple(int(s["axis"]) for s in slot_map),
        data_channel=int(raw["data_channel"]),
        sync_channel=int(raw["sync_channel"]),
        sync_low_slots=(int(raw["sync"]["low_slots"][0]), int(raw["sync"]["low_slots"][1])),
        nominal_cycle_hz=float(raw["nominal_cycle_hz"]),
        cycle_hz_tolerance=float(raw["cycle_hz_tolerance"]),
        frame_columns=tuple(raw["frame_columns"]),
        flags={k: int(v) for k, v in raw["flags"].items() if not k.startswith("$")},
    )


SIGNAL = load_contract()

FLAG_GAP_BEFORE = SIGNAL.flags["gap_before"]
FLAG_CLIPPED = SIGNAL.flags["clipped"]
FLAG_WEAK = SIGNAL.flags["weak_signal"]
FLAG_NOT_LOCKED = SIGNAL.flags["not_locked"]
