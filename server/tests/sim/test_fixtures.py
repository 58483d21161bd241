"""The committed fixtures are what make_fixtures.py makes (the simulator is deterministic)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import soundfile as sf

FIXTURES = Path(__file__).resolve().parents[3] / "fixtures"


def _load_maker():
    spec = importlib.util.spec_from_file_location("make_fixtures", FIXTURES / "make_fixtures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_make_fixtures_reproduces_a_committed_fixture_byte_for_byte(tmp_path):
    maker = _load_maker()
    name = "static_mp3_22k"
    folder = maker.make_fixture(name, tmp_path)
    for file in ("recording.wav", "truth.csv", "truth.json"):
        assert (folder / file).read_bytes() == (FIXTURES / name / file).read_bytes(), file


def test_every_fixture_is_committed_small_and_consistent():
    maker = _load_maker()
    # the simulator's own fixtures (the demo keeps its own folder, fixtures/demo)
    total = sum(f.stat().st_size for name in maker.FIXTURES for f in (FIXTURES / name).rglob("*"))
    assert total < 15e6
    for name, (_, profile, duration_s, _, _) in maker.FIXTURES.items():
        meta = json.loads((FIXTURES / name / "truth.json").read_text())
        info = sf.info(str(FIXTURES / name / "recording.wav"))
        assert meta["profile"] == profile and meta["duration_s"] == duration_s
        assert info.frames == meta["n_samples"] and info.samplerate == meta["sample_rate_hz"]
        header = (FIXTURES / name / "truth.csv").open().readline().strip()
        assert header == "t,s1x,s1y,s1z,s2x,s2y,s2z,s3x,s3y,s3z,s4x,s4y,s4z,s5x,s5y,s5z"
