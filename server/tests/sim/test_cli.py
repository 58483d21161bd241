"""`accmocap simulate` as a person uses it."""

from __future__ import annotations

import json

import numpy as np
import soundfile as sf
from accmocap.cli import main
from accmocap.sim import PROFILES, parameter_table, simulate


def test_simulate_writes_wav_truth_and_sidecar_and_says_so(tmp_path, capsys):
    wav, truth = tmp_path / "out.wav", tmp_path / "truth.csv"
    rc = main(
        [
            "simulate",
            "--motion",
            "wave",
            "--profile",
            "usb",
            "--duration",
            "2",
            "--seed",
            "3",
            "--set",
            "hp_hz=15",
            "--set",
            "swap=1",
            "-o",
            str(wav),
            "--truth",
            str(truth),
        ]
    )
    assert rc == 0
    out = capsys.readouterr().out
    assert "2.00 s at 48000 Hz" in out and "profile usb" in out and "cycle" in out
    info = sf.info(str(wav))
    assert info.samplerate == 48000 and info.frames == 96000 and info.subtype == "PCM_24"
    meta = json.loads((tmp_path / "truth.json").read_text())
    assert meta["params"]["hp_hz"] == 15.0 and meta["params"]["swap"] is True
    rows = np.loadtxt(truth, delimiter=",", skiprows=1)
    assert rows.shape == (961, 16)  # 2 s at 480 Hz, both ends


def test_bad_set_keys_and_values_name_what_is_valid(tmp_path, capsys):
    out = str(tmp_path / "x.wav")
    assert main(["simulate", "--set", "hp_herz=12", "-o", out]) == 2
    err = capsys.readouterr().err
    assert (
        "unknown simulator parameter 'hp_herz'" in err
        and "hp_hz" in err
        and "drop_rate_per_min" in err
    )
    assert main(["simulate", "--set", "encoding=MP3", "-o", out]) == 2
    assert "PCM_16, PCM_24, FLOAT" in capsys.readouterr().err
    assert main(["simulate", "--set", "hp_order=3", "-o", out]) == 2
    assert "hp_order must be 1 or 2" in capsys.readouterr().err
    assert main(["simulate", "--profile", "walkman", "-o", out]) == 2
    assert "ideal" in capsys.readouterr().err
    assert main(["simulate", "--motion", "bvh:/nowhere.bvh", "-o", out]) == 2
    assert "cannot read BVH" in capsys.readouterr().err


def test_parameters_and_profiles_are_listed():
    names = {p["name"] for p in parameter_table()}
    assert {
        "hp_hz",
        "hp_order",
        "hp_q",
        "noise_dbfs",
        "encoding",
        "gain",
        "swap",
        "src_from_hz",
        "drop_rate_per_min",
        "silence_at_s",
        "clock_offset",
    } <= names
    assert {"ideal", "laptop", "usb", "mp3"} <= set(PROFILES)
    for profile in PROFILES.values():
        assert set(profile) <= names


def test_a_minute_at_48k_comes_out_whole_in_blocks():
    # its speed (issue 2: under 10 s) is measured by bench/sim_speed.py, not timed here
    sim = simulate("static", "usb", duration_s=60.0, seed=1)
    sizes = [len(b) for b in sim.blocks()]
    assert sum(sizes) == 60 * 48000
    assert len(sizes) > 1  # written in blocks, never held whole
