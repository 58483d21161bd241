"""Every command that writes files checks each output before the work (its folder exists and
takes a file, it is not an input, not another output): one sentence, exit status 2, nothing
written; and a write that fails late leaves no file, half or whole, behind."""

from __future__ import annotations

import errno
import json
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from accmocap.commands.outputs import Outputs, write_error
from accmocap.errors import UserError

REPO = Path(__file__).resolve().parents[2]
FIX = REPO / "fixtures"
WAV = FIX / "static_usb_48k" / "recording.wav"
SWEEP = FIX / "sweep_laptop_16k" / "recording.wav"
WALK = FIX / "motions" / "cmu-07_01-walk.bvh"


def run(*args: object, fsize: int | None = None) -> subprocess.CompletedProcess:
    def limit() -> None:  # a file size limit: a write that fails late, as on a full disk
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return subprocess.run(
        [sys.executable, "-m", "accmocap.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        preexec_fn=limit,
    )


def one_line(p: subprocess.CompletedProcess) -> str:
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, p.stderr
    assert ".part" not in lines[0]  # the temporary file is ours, not the user's
    return lines[0]


def files_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.fixture
def not_a_wav(tmp_path) -> Path:
    """An input the decoder refuses at once: an output error said instead proves the outputs
    were checked before the input was read."""
    p = tmp_path / "notes.wav"
    p.write_text("not audio")
    return p


@pytest.fixture
def unwritable(tmp_path):
    """A folder that exists but takes no file from us."""
    if os.geteuid() != 0:
        d = tmp_path / "locked"
        d.mkdir()
        d.chmod(0o555)
        yield d
        d.chmod(0o755)
        return
    for d in (Path("/sys"), Path("/proc")):  # root writes anywhere but in these
        try:
            os.close(os.open(d / "accmocap-probe", os.O_WRONLY | os.O_CREAT | os.O_EXCL))
        except OSError as exc:
            if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
                yield d
                return
        else:
            (d / "accmocap-probe").unlink()
    pytest.skip("no folder here refuses root a file")


# -- decode ---------------------------------------------------------------------------------


def test_decode_report_in_a_missing_folder_is_refused_before_the_decode(tmp_path, not_a_wav):
    p = run("decode", not_a_wav, "-o", tmp_path / "f.csv", "--report", tmp_path / "gone" / "r.json")
    line = one_line(p)
    assert "the folder" in line and "gone" in line and "does not exist" in line
    assert "mkdir -p" in line
    assert files_in(tmp_path) == ["notes.wav"]  # no frames.csv, no temporary file


def test_decode_into_a_folder_that_takes_no_file(tmp_path, unwritable, not_a_wav):
    p = run("decode", not_a_wav, "-o", unwritable / "frames.csv")
    line = one_line(p)
    assert str(unwritable) in line
    assert "permission denied" in line or "read-only" in line
    assert not (unwritable / "frames.csv").exists()


def test_decode_never_writes_over_its_input(tmp_path):
    wav = tmp_path / "take.wav"
    shutil.copy(WAV, wav)
    line = one_line(run("decode", wav, "-o", wav))
    assert "also an input" in line and "frames.csv" in line
    assert wav.read_bytes() == WAV.read_bytes()
    assert files_in(tmp_path) == ["take.wav"]


def test_decode_output_and_report_cannot_be_one_file(tmp_path):
    out = tmp_path / "x.csv"
    line = one_line(run("decode", WAV, "-o", out, "--report", out))
    assert "-o and --report name the same file" in line
    assert files_in(tmp_path) == []


def test_decode_output_that_is_a_folder(tmp_path):
    line = one_line(run("decode", WAV, "-o", tmp_path))
    assert "is a folder" in line and "frames.csv" in line


def test_a_decode_that_fails_late_leaves_nothing(tmp_path):
    # frames.csv of this take is ~40 kB: an 8 kB limit stops it mid-take, long after the check
    p = run("decode", WAV, "-o", tmp_path / "f.csv", "--report", tmp_path / "r.json", fsize=8192)
    line = one_line(p)
    assert "f.csv" in line and "nothing was written" in line
    assert files_in(tmp_path) == []


def test_decode_writes_both_outputs_with_the_users_permissions(tmp_path):
    out, rep = tmp_path / "f.csv", tmp_path / "r.json"
    p = run("decode", WAV, "-o", out, "--report", rep, "--quiet")
    assert p.returncode == 0, p.stderr
    assert files_in(tmp_path) == ["f.csv", "r.json"]
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask  # not a temporary file's 0600


def test_decode_to_stdout_and_through_a_link(tmp_path):
    streamed = run("decode", WAV, "-o", "/dev/stdout", "--quiet")  # a pipe: written as it goes
    assert streamed.returncode == 0, streamed.stderr
    assert streamed.stdout.startswith("t,s1x,s1y,s1z,") and len(streamed.stdout.splitlines()) > 200
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "frames.csv").symlink_to(real / "frames.csv")
    p = run("decode", WAV, "-o", tmp_path / "frames.csv", "--quiet")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "frames.csv").is_symlink()  # the link kept, the file it names written
    assert (real / "frames.csv").read_text() == streamed.stdout
    assert files_in(real) == ["frames.csv"]


# -- calibrate-range, retime, export, import, simulate --------------------------------------


def test_calibrate_range_checks_its_output_before_the_decode(tmp_path, not_a_wav):
    line = one_line(run("calibrate-range", not_a_wav, "-o", tmp_path / "gone" / "ranges.json"))
    assert "gone" in line and "does not exist" in line
    line = one_line(run("calibrate-range", SWEEP, "-o", SWEEP))
    assert "also an input" in line


def test_retime_checks_the_map_before_the_take(tmp_path):
    # the take does not exist: the map's folder is said first, and no BVH is written
    p = run(
        "retime",
        WALK,
        tmp_path / "no-take.csv",
        "--pair",
        "RightLeg=4",
        "-o",
        tmp_path / "out.bvh",
        "--map",
        tmp_path / "gone" / "map.csv",
    )
    line = one_line(p)
    assert "map.csv" in line and "gone" in line and "does not exist" in line
    assert files_in(tmp_path) == []


def test_retime_never_writes_over_the_animation(tmp_path):
    anim = tmp_path / "walk.bvh"
    shutil.copy(WALK, anim)
    p = run("retime", anim, tmp_path / "take.csv", "--pair", "RightLeg=4", "-o", anim)
    assert "also an input" in one_line(p)
    assert anim.read_bytes() == WALK.read_bytes()


def test_export_checks_its_output_before_reading_the_session(tmp_path):
    # neither input exists: the output's folder is what is said
    out = tmp_path / "gone" / "take.bvh"
    line = one_line(run("export", tmp_path / "s.json", tmp_path / "f.csv", "-o", out))
    assert "gone" in line and "does not exist" in line
    frames = tmp_path / "frames.csv"
    frames.write_text("t\n")
    line = one_line(run("export", tmp_path / "s.json", frames, "-o", tmp_path / "frames.csv"))
    assert "also an input" in line
    assert frames.read_text() == "t\n"


def test_import_checks_its_outputs_first_and_may_update_its_session(tmp_path):
    session = tmp_path / "s.json"
    session.write_text(json.dumps({"rig": {"bones": []}}))
    line = one_line(
        run("import", WALK, "--session", session, "--export", tmp_path / "gone" / "c.bvh")
    )
    assert "gone" in line and "does not exist" in line
    anim = tmp_path / "walk.bvh"
    shutil.copy(WALK, anim)
    line = one_line(run("import", anim, "--session", session, "--export", anim))
    assert "--export" in line and "also an input" in line
    assert anim.read_bytes() == WALK.read_bytes()
    anim.unlink()
    p = run("import", WALK, "--session", session, "-o", session)  # in place: allowed
    assert p.returncode == 0, p.stderr
    assert len(json.loads(session.read_text())["clips"]) == 1
    assert files_in(tmp_path) == ["s.json"]


def test_simulate_checks_the_truth_before_simulating(tmp_path):
    p = run(
        "simulate",
        "--duration",
        "600",  # ten minutes of audio: the check must come first
        "-o",
        tmp_path / "take.wav",
        "--truth",
        tmp_path / "gone" / "truth.csv",
    )
    line = one_line(p)
    assert "gone" in line and "does not exist" in line
    assert files_in(tmp_path) == []


def test_simulate_writes_three_files_and_names_them_in_the_sidecar(tmp_path):
    p = run(
        "simulate",
        "--duration",
        "1",
        "-o",
        tmp_path / "take.wav",
        "--truth",
        tmp_path / "truth.csv",
    )
    assert p.returncode == 0, p.stderr
    assert files_in(tmp_path) == ["take.wav", "truth.csv", "truth.json"]
    meta = json.loads((tmp_path / "truth.json").read_text())
    assert meta["wav"] == "take.wav" and meta["truth"]["csv"] == "truth.csv"


# -- the sentences ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "code, named, says",
    [  # a write on a full disk names no file; an open names the file it could not open
        (errno.ENOSPC, False, "no space left on the disk"),
        (errno.EDQUOT, False, "no space left on the disk"),
        (errno.EFBIG, False, "larger than this file system"),
        (errno.EACCES, True, "permission denied in the folder"),
        (errno.EROFS, True, "is read-only"),
        (errno.ENOENT, True, "does not exist"),
    ],
)
def test_a_write_that_fails_inside_the_block_is_one_sentence_and_leaves_nothing(
    tmp_path, code, named, says
):
    out = tmp_path / "frames.csv"
    with pytest.raises(UserError) as caught, Outputs() as outputs:
        part = outputs.add("-o", out, "frames.csv")
        assert part is not None and part.exists() and part.parent == tmp_path
        part.write_text("half a take")
        raise OSError(code, os.strerror(code), *([str(part)] if named else []))
    assert says in str(caught.value) and str(out) in str(caught.value)
    assert ".part" not in str(caught.value)
    assert files_in(tmp_path) == []


def test_an_input_that_cannot_be_read_is_not_blamed_on_an_output(tmp_path):
    with pytest.raises(FileNotFoundError), Outputs() as outputs:
        outputs.add("-o", tmp_path / "out.csv", "out.csv")
        (tmp_path / "missing.csv").read_text()
    assert files_in(tmp_path) == []


def test_the_sentence_for_an_unknown_error_still_names_the_file(tmp_path):
    e = write_error(OSError(errno.EIO, "Input/output error"), tmp_path / "x.csv")
    assert str(tmp_path / "x.csv") in str(e) and "Input/output error" in str(e)
