"""`accmocap retime` as an animator runs it (issue 14): a walk keyed 2.5x slower, retimed to a
take acted at real speed; and every bad input refused with one sentence, exit status 2, and
nothing written (item 6)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from accmocap.decode.result import write_frames_csv
from accmocap.retime.bvh_resample import resample_channels
from accmocap.sim.bvh import BvhMotion, parse_bvh

REPO = Path(__file__).resolve().parents[2]
WALK = REPO / "fixtures" / "motions" / "cmu-07_01-walk.bvh"
BONES = "Spine,RightUpLeg,RightLeg,LeftUpLeg,LeftLeg"  # sensors 1..5 of the take
SLOW = 2.5


def run(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "accmocap.cli", "retime", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def write_bvh(bvh, frames: np.ndarray, frame_time_s: float, out: Path) -> Path:
    head = WALK.read_text().partition("MOTION")[0]
    rows = "".join(" ".join(f"{v:.5f}" for v in r) + "\n" for r in frames)
    out.write_text(f"{head}MOTION\nFrames: {len(frames)}\nFrame Time: {frame_time_s:.7f}\n{rows}")
    return out


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict:
    d = tmp_path_factory.mktemp("retime")
    bvh = parse_bvh(WALK)
    real = write_bvh(bvh, bvh.frames[1:], bvh.frame_time_s, d / "walk.bvh")  # no rest frame
    walk = parse_bvh(real)
    # the animation: the walk keyed at 30 fps, 2.5x slower
    duration = (len(walk.frames) - 1) * walk.frame_time_s
    s = np.arange(0.0, duration * SLOW, 1 / 30)
    slow = write_bvh(walk, resample_channels(walk, s / SLOW), 1 / 30, d / "slow.bvh")
    # the take: what the five sensors read at real speed, in g, 59.7 frames per second
    motion = BvhMotion(str(real), 6.0, 1, {"bones": BONES})
    t = np.arange(0.0, motion.stop_s + 1.0, 1 / 59.7)
    a = motion.specific_force_g(t).reshape(len(t), 15)
    a += np.random.default_rng(0).normal(scale=0.003, size=a.shape)
    take = d / "take.csv"
    write_frames_csv(take, t, a, np.zeros(len(t), dtype=int))
    still = d / "still.csv"
    write_frames_csv(still, t, np.tile(a[:1], (len(t), 1)), np.zeros(len(t), dtype=int))
    no_s4 = d / "no_sensor4.csv"
    b = a.copy()
    b[:, 9:12] = 0.002
    write_frames_csv(no_s4, t, b, np.zeros(len(t), dtype=int))
    full_scale = d / "full_scale.csv"
    write_frames_csv(full_scale, t, 0.3 * a, np.zeros(len(t), dtype=int))
    short = write_bvh(walk, walk.frames[:60], walk.frame_time_s, d / "short.bvh")  # 0.49 s
    return {
        "real": real,
        "slow": slow,
        "take": take,
        "still": still,
        "no_s4": no_s4,
        "short": short,
        "full_scale": full_scale,
        "truth": {"motion": motion, "S": float(s[-1])},
    }


@pytest.mark.parametrize("method", ["dtw", "smooth", "linear"])
def test_retime_writes_a_bvh_and_a_map_on_the_takes_clock(files, method, tmp_path):
    out, mp = tmp_path / "out.bvh", tmp_path / "map.csv"
    p = run(
        files["slow"], files["take"], "--pair", "RightLeg=3", "--pair", "LeftLeg=5",
        "--method", method, "--fps", "30", "-o", out, "--map", mp,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    lines = mp.read_text().splitlines()
    assert lines[0] == "t,source_t"
    m = np.loadtxt(mp, delimiter=",", skiprows=1)
    S = files["truth"]["S"]
    assert np.all(np.diff(m[:, 0]) == pytest.approx(1 / 30, abs=2e-6))
    assert np.all(np.diff(m[:, 1]) > 0)  # strictly increasing
    assert m[0, 1] == pytest.approx(0.0, abs=1e-6) and m[-1, 1] == pytest.approx(S, abs=1e-5)
    # against the truth: the simulator's take shows motion time motion_time(t), i.e. source
    # time SLOW * motion_time(t); median timing error on the take's clock
    motion = files["truth"]["motion"]
    t_fine = np.arange(0.0, motion.stop_s + 1.0, 0.0005)
    s_fine = SLOW * motion.motion_time(t_fine)
    t_true = np.interp(m[:, 1], s_fine, t_fine)
    err_ms = 1000 * np.abs(m[:, 0] - t_true)
    assert np.median(err_ms) < (20 if method == "dtw" else 60), method
    # linear and smooth through the take's ease in and out too (38 / 27 ms; straight ends there:
    # 180 / 99 ms)
    if method != "dtw":
        assert np.percentile(err_ms, 95) < 60, method
    # the BVH: the same hierarchy, one frame per map row, the channels of the input there
    bvh_out, slow = parse_bvh(out), parse_bvh(files["slow"])
    assert [j.name for j in bvh_out.joints] == [j.name for j in slow.joints]
    assert len(bvh_out.frames) == len(m)
    assert bvh_out.frame_time_s == pytest.approx(1 / 30, abs=1e-6)
    want = resample_channels(slow, m[:, 1])
    assert np.allclose(bvh_out.frames[:, :3], want[:, :3], atol=1e-4)  # root position


def bad(files, tmp_path, *args) -> str:
    out, mp = tmp_path / "out.bvh", tmp_path / "map.csv"
    p = run(*args, "-o", out, "--map", mp)
    assert p.returncode == 2, p.stderr
    assert not out.exists() and not mp.exists()
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr
    return lines[0]


def test_a_take_that_does_not_move_has_no_peaks(files, tmp_path):
    msg = bad(files, tmp_path, files["slow"], files["still"], "--pair", "RightLeg=3")
    assert "no acceleration peaks in still.csv" in msg


def test_an_animation_shorter_than_a_second_is_refused(files, tmp_path):
    msg = bad(files, tmp_path, files["short"], files["take"], "--pair", "RightLeg=3")
    assert "short.bvh lasts only 0.49 s" in msg and "at least 1 s" in msg


def test_a_pair_naming_a_missing_joint_lists_the_joints(files, tmp_path):
    msg = bad(files, tmp_path, files["slow"], files["take"], "--pair", "RightKnee=3")
    assert "no joint 'RightKnee' in slow.bvh" in msg and "RightLeg" in msg


def test_a_sensor_not_in_the_take_is_refused(files, tmp_path):
    msg = bad(files, tmp_path, files["slow"], files["no_s4"], "--pair", "LeftUpLeg=4")
    assert "sensor 4 is not in no_sensor4.csv" in msg
    msg = bad(files, tmp_path, files["slow"], files["take"], "--pair", "LeftUpLeg=7")
    assert "sensor 7 is not on the board" in msg


def test_a_take_without_range_calibration_is_refused(files, tmp_path):
    wav = REPO / "fixtures" / "walk_slow_mp3_22k" / "recording.wav"
    msg = bad(files, tmp_path, files["slow"], wav, "--pair", "RightLeg=3")
    assert "recording.wav has no range calibration: add --range ranges.json" in msg
    msg = bad(files, tmp_path, files["slow"], files["full_scale"], "--pair", "RightLeg=3")
    assert "full_scale.csv is not range-calibrated" in msg and "--range" in msg


def test_a_malformed_pair_says_how_to_write_it(files, tmp_path):
    msg = bad(files, tmp_path, files["slow"], files["take"], "--pair", "RightLeg:3")
    assert "write it JOINT=SENSOR" in msg


@pytest.mark.parametrize("method", ["dtw", "smooth", "linear"])
def test_a_users_pin_is_kept_exactly(files, method):
    from accmocap.retime.animation import SensorPair, load_animation
    from accmocap.retime.retime import retime
    from accmocap.retime.take import load_take

    anim = load_animation(files["slow"], [SensorPair("RightLeg", 3), SensorPair("LeftLeg", 5)])
    take = load_take(files["take"], None, [3, 5])
    pin = (1.7, 3.0)  # 1.7 s into the take shows 3.0 s of the animation, whatever the curves say
    result = retime(anim, take, [3, 5], method, pins=[pin])
    assert result.source_at(np.array([pin[0]]))[0] == pytest.approx(pin[1], abs=1e-9)
    assert (pin[0], pin[1], True) in result.pairs
    t = np.linspace(result.start_s, result.end_s, 500)
    assert np.all(np.diff(result.source_at(t)) >= 0)


def test_a_pin_where_the_take_is_still_is_kept(files):
    """The clip may not play where the take is still after its motion, unless a pin says so."""
    from accmocap.mocap.dtw_span import moving_rows
    from accmocap.retime.animation import SensorPair, load_animation
    from accmocap.retime.retime import _Problem, retime
    from accmocap.retime.take import load_take

    anim = load_animation(files["slow"], [SensorPair("RightLeg", 3), SensorPair("LeftLeg", 5)])
    take = load_take(files["take"], None, [3, 5])
    prob = _Problem(anim, take, [3, 5])
    last = float(prob.t[moving_rows(prob.measured)[1]])
    assert last + 0.4 < prob.t[-1]  # the take ends still
    free = retime(anim, take, [3, 5], "dtw")
    assert free.end_s <= last + 0.15  # the clip does not play on into the stillness
    pin = (last + 0.3, 0.98 * anim.duration_s)
    result = retime(anim, take, [3, 5], "dtw", pins=[pin])
    assert result.source_at(np.array([pin[0]]))[0] == pytest.approx(pin[1], abs=1e-9)


def test_the_turn_channels_agree_under_the_true_warp_whatever_the_mounting(files):
    """Beside |a| - 1, dtw compares how fast the specific force turns in the sensor's own frame
    (the take) and in the bone's frame (the animation): the simulator mounts each sensor at a
    random rotation, which the turn rate does not see. Under the true warp the two agree; the
    force turned in the global frame instead (the bone's orientation left out) does not."""
    from accmocap.retime.animation import SensorPair, load_animation
    from accmocap.retime.retime import TURN_WEIGHT, _Problem
    from accmocap.retime.take import load_take

    assert TURN_WEIGHT > 0
    anim = load_animation(files["slow"], [SensorPair("RightLeg", 3), SensorPair("LeftLeg", 5)])
    take = load_take(files["take"], None, [3, 5])
    prob = _Problem(anim, take, [3, 5])
    assert prob.measured.shape[1] == 4  # |a| - 1 and the turn channel of each pair
    motion, S = files["truth"]["motion"], files["truth"]["S"]
    truth = np.minimum(SLOW * motion.motion_time(prob.t), S)
    turns = prob.measured[:, 2:]
    off = np.abs(turns - prob.synthesise(truth)[:, 2:]).mean(axis=0) / turns.mean(axis=0)
    anim.bone_rot = np.broadcast_to(np.eye(3), anim.bone_rot.shape).copy()
    unturned = np.abs(turns - prob.synthesise(truth)[:, 2:]).mean(axis=0) / turns.mean(axis=0)
    assert np.all(off < 0.15), off
    assert np.all(unturned > 3 * off), (off, unturned)


def test_the_clips_source_clock_low_pass_keeps_its_ends_moving(files):
    """The animation's points are low-passed on its own clock before they are resynthesised;
    a clip cut mid-motion moves at its first and last key, and a filter that starts and ends
    at rest stopped it there (a deceleration the take, played from the same motion, does not
    show). Under the true warp the take's ease out (the simulator slows the motion to rest)
    and the clip's resynthesis agree: mean |difference| over the channels below 0.06 (0.070
    with the ends stopped)."""
    from accmocap.retime.animation import SensorPair, load_animation
    from accmocap.retime.retime import _Problem, lowpass_keeping_ends
    from accmocap.retime.take import load_take

    # a point moving at constant speed keeps its speed to the last key: no acceleration
    x = np.linspace(0.0, 3.0, 90)[:, None] * np.array([1.0, -0.5, 0.2])
    y = lowpass_keeping_ends(x, 3.75, 30.0)
    assert np.abs(np.diff(y, 2, axis=0)).max() < 1e-6  # the plain filter: 0.011
    anim = load_animation(files["slow"], [SensorPair("RightLeg", 3), SensorPair("LeftLeg", 5)])
    take = load_take(files["take"], None, [3, 5])
    prob = _Problem(anim, take, [3, 5])
    prob.smooth_on_source_clock(SLOW)
    motion, S = files["truth"]["motion"], files["truth"]["S"]
    truth = np.minimum(SLOW * motion.motion_time(prob.t), S)
    ease_out = (prob.t >= motion.end_s) & (prob.t < motion.stop_s)
    off = np.abs(prob.measured - prob.synthesise(truth))[ease_out].mean()
    assert off < 0.06, off


def _true_warp_mismatch(anim_path, take_path, pairs, motion, S):
    """Mean |take - resynthesis| per channel under the true warp (the clip low-passed on its
    own clock at the true pace), and the take's grid."""
    from accmocap.retime.animation import load_animation
    from accmocap.retime.retime import _Problem
    from accmocap.retime.take import load_take

    sensors = [p.sensor for p in pairs]
    anim = load_animation(anim_path, pairs)
    prob = _Problem(anim, load_take(take_path, None, sensors), sensors)
    prob.smooth_on_source_clock(SLOW)
    truth = np.minimum(SLOW * motion.motion_time(prob.t), S)
    return np.abs(prob.measured - prob.synthesise(truth)), prob.t


def test_the_resynthesis_matches_the_take_under_the_true_warp(files):
    """The clip's points are low-passed on its own clock at SOURCE_SMOOTH_HZ (8 Hz) of real
    time, what the 30 fps keys need, not at the compared 6 Hz, which smeared what a body does
    quickly. Under the true warp the walk's resynthesis and take differ by 0.049 on average
    over the channels (0.0545 at 6 Hz)."""
    from accmocap.retime.animation import SensorPair

    pairs = [SensorPair("RightLeg", 3), SensorPair("LeftLeg", 5)]
    off, _ = _true_warp_mismatch(
        files["slow"], files["take"], pairs, files["truth"]["motion"], files["truth"]["S"]
    )
    assert off.mean() < 0.052, off.mean()
    assert off[:, :2].mean() < 0.067, off[:, :2].mean()  # |a| - 1 alone: 0.063 (0.071 at 6 Hz)


def test_the_pirouettes_first_snap_is_resynthesised_as_the_take_plays_it(tmp_path):
    """The pirouette's first key is a pose 177 degrees from the next: the take, easing in,
    plays that snap slowly over its first 0.3 s, where the clip's low-pass on its own clock at
    6 Hz smeared it away. Mean |take - resynthesis| during the ease in under the true warp:
    0.048 at 8 Hz (0.072 at 6 Hz)."""
    from accmocap.retime.animation import SensorPair

    src = REPO / "fixtures" / "motions" / "pirouette.bvh"
    bvh = parse_bvh(src)
    head = src.read_text().partition("MOTION")[0]

    def write(frames: np.ndarray, frame_time_s: float, out: Path) -> Path:
        rows = "".join(" ".join(f"{v:.5f}" for v in r) + "\n" for r in frames)
        body = f"MOTION\nFrames: {len(frames)}\nFrame Time: {frame_time_s:.7f}\n{rows}"
        out.write_text(head + body)
        return out

    duration = (len(bvh.frames) - 1) * bvh.frame_time_s
    s = np.arange(0.0, duration * SLOW, 1 / 30)
    slow = write(resample_channels(bvh, s / SLOW), 1 / 30, tmp_path / "slow.bvh")
    motion = BvhMotion(str(src), 6.0, 1, {"bones": "chest,rthigh,rshin,lthigh,lshin"})
    t = np.arange(0.0, motion.stop_s + 1.0, 1 / 59.7)
    a = motion.specific_force_g(t).reshape(len(t), 15)
    a += np.random.default_rng(0).normal(scale=0.003, size=a.shape)
    take = tmp_path / "take.csv"
    write_frames_csv(take, t, a, np.zeros(len(t), dtype=int))
    pairs = [SensorPair("rshin", 3), SensorPair("lshin", 5)]
    off, grid = _true_warp_mismatch(slow, take, pairs, motion, float(s[-1]))
    ease_in = grid < motion.ramp_s
    assert off[ease_in].mean() < 0.058, off[ease_in].mean()
    assert off.mean() < 0.039, off.mean()  # all frames: 0.035 (0.044 at 6 Hz)


def test_a_clip_moving_at_an_end_may_be_eased_there(files):
    """dtw eases an end from (to) rest only where the clip moves at that key (a point's step
    there at least half its median step): the walk cut mid-stride moves at both; held for its
    last keys, it ends at rest."""
    from accmocap.retime.animation import SensorPair, load_animation
    from accmocap.retime.retime import moving_ends

    anim = load_animation(files["slow"], [SensorPair("RightLeg", 3), SensorPair("LeftLeg", 5)])
    assert moving_ends(anim.points_m) == (True, True)
    held = np.concatenate([anim.points_m, np.repeat(anim.points_m[-1:], 3, axis=0)])
    assert moving_ends(held) == (True, False)
