"""Any board, any card: no slot is ever shifted (issue 9, DESIGN.md section 1).

Hypothesis draws a board (where the reference sits, the supply, the sensors' sensitivity), a
sound card of the matrix, a gain imbalance between the channels, inverted and swapped channels
and a seed, and simulates a take of held poses with moves between them. Without any board
profile, the Python decoder and its TypeScript twin (web/bench/decode-lines.ts, one Node process
for the whole run) must each either refuse the take with the sentence that says to move a limb,
or give frames in which every decoded channel correlates best with its own true channel.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
from accmocap.decode import DecodeError, decode_file
from accmocap.decode.analysis import STILL_MESSAGE
from accmocap.sim import simulate_to_wav
from accmocap.sim.metrics import truth_at_frames
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .helpers import REPO

CARDS = ["ideal", "laptop", "usb", "mp3", "mp3_32k", "lowrate"]
WEB = REPO / "web"


def slot_shifted(t_s: np.ndarray, values: np.ndarray, truth_csv: Path, cycle_hz: float) -> bool:
    """Some decoded channel correlates better with another true channel than with its own."""
    tv = np.loadtxt(truth_csv, delimiter=",", skiprows=1)
    truth = truth_at_frames(tv[:, 0], tv[:, 1:], t_s, cycle_hz)
    ok = np.all(np.isfinite(values), axis=1)
    v, t = values[ok], truth[ok]
    v = (v - v.mean(0)) / (v.std(0) + 1e-12)
    t = (t - t.mean(0)) / (t.std(0) + 1e-12)
    corr = np.abs(v.T @ t)
    return bool(np.any(np.argmax(corr, axis=1) != np.arange(corr.shape[0])))


@pytest.fixture(scope="module")
def twin():
    """The TypeScript demultiplexer, one line per take (skipped without Node and web/)."""
    npx = shutil.which("npx")
    if npx is None or not (WEB / "node_modules" / "vite-node").exists():
        pytest.skip("needs Node and web/node_modules (make setup)")
    proc = subprocess.Popen(
        [npx, "vite-node", "bench/decode-lines.ts"],
        cwd=WEB,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )

    def decode(wav: Path) -> dict:
        assert proc.stdin is not None and proc.stdout is not None
        proc.stdin.write(json.dumps({"wav": str(wav), "board": None}) + "\n")
        proc.stdin.flush()
        return json.loads(proc.stdout.readline())

    yield decode
    proc.stdin.close()
    proc.wait(timeout=30)


boards = st.fixed_dictionaries(
    {
        "reference_volts": st.floats(0.2, 3.1),
        "supply_volts": st.sampled_from([3.3, 3.0, 5.0]),
        "sensor_volts_per_g": st.floats(0.3, 0.8),
        "imbalance_db": st.floats(-6.0, 6.0),
        "invert_left": st.booleans(),
        "invert_right": st.booleans(),
        "swap": st.booleans(),
    }
)


@settings(
    max_examples=10,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(board=boards, card=st.sampled_from(CARDS), seed=st.integers(0, 10_000))
def test_no_decoded_channel_ever_reads_another_slot(twin, board, card, seed):
    # a 5 V supply leaves room for the reference anywhere below 3.1 V; keep it inside
    board = board | {"reference_volts": min(board["reference_volts"], board["supply_volts"] - 0.2)}
    with tempfile.TemporaryDirectory() as d:
        wav, truth = Path(d) / "take.wav", Path(d) / "truth.csv"
        meta = simulate_to_wav(
            wav, truth, motion="static", profile=card, duration_s=8, seed=seed, overrides=board
        )
        try:
            py = decode_file(wav)
        except DecodeError as exc:
            assert str(exc) == STILL_MESSAGE
            py = None
        if py is not None:
            assert not slot_shifted(py.t_s, py.values, truth, meta["cycle_hz"]), py.report
            assert py.report["sync_polarity"] == ("inverted" if board["invert_right"] else "normal")
        ts = twin(wav)
        assert "error" not in ts, ts
        # the twins decide alike: both refuse, or both decode
        assert ts["refused"] == (py is None), ts.get("message")
        if py is not None:
            assert ts["start_edge"] == py.report["start_edge"]["decided_by"]
            assert ts["sync_polarity"] == py.report["sync_polarity"]
            t_ts, v_ts = np.asarray(ts["t"]), np.asarray(ts["v"])
            assert not slot_shifted(t_ts, v_ts, truth, meta["cycle_hz"])
