"""Same seed, same bytes; the blocks are an implementation detail, not part of the result."""

from __future__ import annotations

import hashlib

import numpy as np
from accmocap.sim import simulate, simulate_to_wav
from accmocap.sim import simulation as simulation_module

FAULTS = {"drop_rate_per_min": 30, "repeat_rate_per_min": 30, "silence_at_s": 1.0, "silence_s": 0.3}


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_two_runs_with_one_seed_write_identical_files(tmp_path):
    for profile in ("ideal", "mp3"):
        digests = []
        for run in ("a", "b"):
            d = tmp_path / profile / run
            d.mkdir(parents=True)
            simulate_to_wav(d / "rec.wav", d / "truth.csv", "sweep", profile, 3.0, 9, FAULTS)
            digests.append([_digest(d / n) for n in ("rec.wav", "truth.csv", "truth.json")])
        assert digests[0] == digests[1]


def test_another_seed_gives_another_recording():
    a = simulate("static", "usb", 1.0, seed=1).audio()
    b = simulate("static", "usb", 1.0, seed=2).audio()
    assert not np.array_equal(a, b)


def test_block_size_does_not_change_the_samples(monkeypatch):
    base = simulate("wave", "laptop", 3.0, seed=4, overrides=FAULTS).audio()
    monkeypatch.setattr(simulation_module, "BLOCK_S", 0.37)
    small = simulate("wave", "laptop", 3.0, seed=4, overrides=FAULTS).audio()
    assert len(small) == len(base)
    # filters restart nowhere, noise is indexed by sample: equal to rounding of 1 LSB at most
    assert np.abs(small - base).max() <= 2.0**-15
