"""Recordings shared by the simulator tests (made once per session)."""

from __future__ import annotations

import pytest
from accmocap.sim import simulate


@pytest.fixture(scope="session")
def ideal_static():
    """12 s of static poses through an ideal card, noise off: (Simulation, audio (n, 2))."""
    sim = simulate("static", "ideal", duration_s=12.0, seed=11)
    return sim, sim.audio()


@pytest.fixture(scope="session")
def usb_static():
    sim = simulate("static", "usb", duration_s=12.0, seed=11)
    return sim, sim.audio()
