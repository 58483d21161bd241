"""`accmocap export` and `accmocap import` as a person uses them: files in, files out, one
sentence and exit status 2 for what cannot be used, nothing half-written."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from accmocap.cli import main
from conftest import validate_gltf


@pytest.fixture
def files(take, tmp_path):
    doc, t, v, _ = take
    session = tmp_path / "session.json"
    session.write_text(json.dumps({"document": doc}))  # as GET /api/s/<link> answers
    frames = tmp_path / "frames_g.csv"
    cols = ",".join(["t"] + [f"s{k}{a}" for k in range(1, 6) for a in "xyz"] + ["flags"])
    np.savetxt(
        frames,
        np.column_stack([t, v, np.zeros(len(t))]),
        delimiter=",",
        header=cols,
        comments="",
        fmt="%.9f",
    )
    return session, frames


def test_export_writes_each_format(files, tmp_path, capsys):
    session, frames = files
    for suffix in ("bvh", "glb", "csv"):
        out = tmp_path / f"take.{suffix}"
        assert (
            main(
                [
                    "export",
                    str(session),
                    str(frames),
                    "-o",
                    str(out),
                    "--fps",
                    "30",
                    "--units",
                    "cm",
                    "--start",
                    "2",
                    "--end",
                    "4",
                ]
            )
            == 0
        )
        assert "61 frames at 30 fps" in capsys.readouterr().err
    text = (tmp_path / "take.bvh").read_text()
    assert "Frames: 61\n" in text
    assert "OFFSET 0.000000 10.000000 0.000000" in text  # the hips in centimetres
    assert validate_gltf(tmp_path / "take.glb")["numErrors"] == 0
    rows = np.loadtxt(tmp_path / "take.csv", delimiter=",", skiprows=1)
    assert rows.shape == (61, 1 + 7 * 19)
    assert rows[:, 1:4].max() > 50  # Hips.p* in cm: 90 cm up


def test_import_maps_joints_and_exports_the_clip_again(files, tmp_path, capsys):
    session, frames = files
    bvh = tmp_path / "take.bvh"
    assert main(["export", str(session), str(frames), "-o", str(bvh)]) == 0
    out = tmp_path / "with_clip.json"
    again = tmp_path / "again.bvh"
    assert (
        main(
            ["import", str(bvh), "--session", str(session), "-o", str(out), "--export", str(again)]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "RightArm -> right_upper_arm" in err and "60 fps" in err
    clip = json.loads(out.read_text())["clips"][0]
    assert clip["format"] == "bvh" and clip["bone_map"]["Spine"] == "torso"
    # the round trip keeps every number the clip drives (the same skeleton, the same poses)
    a = bvh.read_text().split("MOTION")[1].split("\n", 3)[3]
    b = again.read_text().split("MOTION")[1].split("\n", 3)[3]
    A = np.loadtxt(a.splitlines())
    B = np.loadtxt(b.splitlines())
    assert A.shape == B.shape
    assert np.abs(A - B).max() < 0.05  # degrees (and metres): 4 decimals written, re-read


@pytest.mark.parametrize(
    "content, says",
    [
        (
            (
                "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation"
                "\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n0 0 0\n"
            ),
            "truncated",
        ),
        ("hello", "neither BVH nor glTF"),
    ],
)
def test_unusable_files_exit_2_with_one_sentence(tmp_path, content, says):
    bad = tmp_path / "bad.bvh"
    bad.write_text(content)
    r = subprocess.run(
        [sys.executable, "-m", "accmocap.cli", "import", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 2
    assert says in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr


def test_a_failed_export_leaves_no_file(files, tmp_path):
    session, frames = files
    doc = json.loads(session.read_text())
    bones = doc["document"]["rig"]["bones"]
    parents = {b.get("parent") for b in bones}
    next(b for b in bones if b["name"] not in parents)["name"] = "tentacle"  # a leaf
    session.write_text(json.dumps(doc))
    out = tmp_path / "take.bvh"
    r = subprocess.run(
        [sys.executable, "-m", "accmocap.cli", "export", str(session), str(frames), "-o", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 2 and "'tentacle'" in r.stderr and "humanoid name" in r.stderr
    assert list(tmp_path.glob("take.bvh*")) == [] and list(tmp_path.glob(".take*")) == []
