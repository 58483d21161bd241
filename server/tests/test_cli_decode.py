"""`accmocap decode` and `accmocap calibrate-range` as a person runs them: files written, one clear
line on stderr for bad input, exit status not 0, never a traceback (issue 3 item 6)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

REPO = Path(__file__).resolve().parents[2]
FIX = REPO / "fixtures"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "accmocap.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def test_decode_writes_frames_and_report(tmp_path):
    out, rep = tmp_path / "frames.csv", tmp_path / "report.json"
    p = run(
        "decode",
        str(FIX / "static_usb_48k" / "recording.wav"),
        "-o",
        str(out),
        "--report",
        str(rep),
    )
    assert p.returncode == 0, p.stderr
    header = out.read_text().splitlines()[0]
    assert header == "t,s1x,s1y,s1z,s2x,s2y,s2z,s3x,s3y,s3z,s4x,s4y,s4z,s5x,s5y,s5z,flags"
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    report = json.loads(rep.read_text())
    assert data.shape == (report["frames"], 17)
    assert report["coupling"]["order"] == 2
    assert "frames from" in p.stderr  # the one-line summary


def test_calibrate_range_then_decode_in_g(tmp_path):
    ranges = tmp_path / "ranges.json"
    p = run("calibrate-range", str(FIX / "sweep_laptop_16k" / "recording.wav"), "-o", str(ranges))
    assert p.returncode == 0, p.stderr
    assert "sensor 5" in p.stderr
    out = tmp_path / "g.csv"
    p = run(
        "decode",
        str(FIX / "sweep_laptop_16k" / "recording.wav"),
        "-o",
        str(out),
        "--range",
        str(ranges),
    )
    assert p.returncode == 0, p.stderr
    g = np.loadtxt(out, delimiter=",", skiprows=1)[:, 1:-1].reshape(-1, 5, 3)
    assert np.median(np.abs(np.linalg.norm(g, axis=2) - 1)) < 0.01
    # the calibration keeps the polarity it was made with, and refuses a recording decoded with
    # the other (it would mirror every sensor)
    cal = json.loads(ranges.read_text())
    assert cal["data_polarity"] == "normal"
    cal["data_polarity"] = "inverted"
    ranges.write_text(json.dumps(cal))
    p = run(
        "decode",
        str(FIX / "sweep_laptop_16k" / "recording.wav"),
        "-o",
        str(out),
        "--range",
        str(ranges),
    )
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert "decoded as inverted, this recording's as normal" in lines[0]


BOARD = REPO / "shared" / "boards" / "accmocap-v1.json"


def test_decode_with_a_board_profile_tells_the_data_polarity_from_the_board(tmp_path):
    rep = tmp_path / "report.json"
    p = run(
        "decode",
        str(FIX / "faults_laptop_44k" / "recording.wav"),
        "-o",
        str(tmp_path / "f.csv"),
        "--board",
        str(BOARD),
        "--report",
        str(rep),
    )
    assert p.returncode == 0, p.stderr
    report = json.loads(rep.read_text())
    assert report["board"] == "accmocap-v1"
    assert report["data_polarity_from"] == "board profile"
    # the fixture's left channel is inverted (fixtures/make_fixtures.py)
    assert report["data_polarity"] == "inverted"


def test_a_bad_board_profile_is_one_clear_line(tmp_path):
    bad = tmp_path / "board.json"
    bad.write_text(
        json.dumps(
            {"name": "mine", "supply_volts": 3.3, "reference_volts": 5.0, "sensor_volts_per_g": 0.3}
        )
    )
    p = run(
        "decode",
        str(FIX / "static_usb_48k" / "recording.wav"),
        "-o",
        str(tmp_path / "f.csv"),
        "--board",
        str(bad),
    )
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert "not a valid board profile" in lines[0] and "reference_volts" in lines[0]


def bad_inputs(tmp: Path) -> dict[str, tuple[Path, str]]:
    text = tmp / "notes.wav"
    text.write_text("not audio at all\n" * 100)
    mono = tmp / "mono.wav"
    sf.write(mono, np.zeros(44100), 44100)
    silence = tmp / "silence.wav"
    sf.write(silence, np.zeros((44100 * 2, 2)), 44100, subtype="PCM_16")
    cut = tmp / "cut.wav"
    cut.write_bytes((FIX / "static_usb_48k" / "recording.wav").read_bytes()[:2000])
    return {
        "text": (text, "not an audio file"),
        "mono": (mono, "mono"),
        "silence": (silence, "silent"),
        "missing": (tmp / "nope.wav", "no such file"),
        "cut to a few samples": (cut, "too short"),
    }


@pytest.mark.parametrize("case", ["text", "mono", "silence", "missing", "cut to a few samples"])
def test_bad_input_is_one_clear_line(tmp_path, case):
    path, words = bad_inputs(tmp_path)[case]
    p = run("decode", str(path), "-o", str(tmp_path / "f.csv"))
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and words in lines[0], p.stderr
    assert not (tmp_path / "f.csv").exists()


def test_a_static_recording_is_no_sweep(tmp_path):
    p = run(
        "calibrate-range",
        str(FIX / "static_ideal_48k" / "recording.wav"),
        "-o",
        str(tmp_path / "r.json"),
    )
    assert p.returncode == 2 and "orientations" in p.stderr and "Traceback" not in p.stderr


def test_a_bad_ranges_file(tmp_path):
    bad = tmp_path / "ranges.json"
    bad.write_text("{not json")
    p = run(
        "decode",
        str(FIX / "static_ideal_48k" / "recording.wav"),
        "-o",
        str(tmp_path / "f.csv"),
        "--range",
        str(bad),
    )
    assert p.returncode == 2 and "not JSON" in p.stderr


@pytest.mark.parametrize(
    "args",
    [
        ("decode", "{wav}", "-o", "{missing}/frames.csv"),
        ("decode", "{wav}", "-o", "{tmp}/frames.csv", "--report", "{missing}/report.json"),
        ("calibrate-range", "{sweep}", "-o", "{missing}/ranges.json"),
    ],
)
def test_an_output_in_a_folder_that_does_not_exist_is_one_line(tmp_path, args):
    values = {
        "wav": str(FIX / "static_usb_48k" / "recording.wav"),
        "sweep": str(FIX / "sweep_laptop_16k" / "recording.wav"),
        "missing": str(tmp_path / "no such folder"),
        "tmp": str(tmp_path),
    }
    p = run(*(a.format(**values) for a in args))
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert "no such folder" in lines[0] and "does not exist" in lines[0]
    assert ".part" not in lines[0]
