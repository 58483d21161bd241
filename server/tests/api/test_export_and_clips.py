"""Export and clip import through the API, on the demo session (decoded by the real worker):
a view link downloads the take as BVH, GLB and CSV solved as the page shows it; an edit link
imports that BVH back as a clip, which plays the same poses and exports again; files that
cannot be used get one sentence and change nothing."""

from __future__ import annotations

import io

import numpy as np
import pytest
from accmocap.clips import read_clip
from accmocap.clips.mapping import rig_rotations
from accmocap.export.pose import export_frames, iter_poses, take_source
from accmocap.export.skeleton import humanoid_name


@pytest.fixture(params=["sqlite"])
def db_url(request, tmp_path):  # storage is covered elsewhere; the maths is what is new here
    return None


@pytest.fixture
def demo(ws, worker):
    made = ws.post("/demo", json={}).json()
    while worker.run_once():
        pass
    return made


def _calibrated_frames(client, token, rec_id):
    url = f"/api/s/{token}/recordings/{rec_id}/frames.csv"
    csv = client.get(url, params={"calibrated": 1}).text
    rows = np.loadtxt(io.StringIO(csv), delimiter=",", skiprows=1)
    return rows[:, 0], rows[:, 1:16]


def test_view_link_exports_the_solved_take_and_it_comes_back_as_a_clip(client, demo):
    view, edit = demo["view_token"], demo["edit_token"]
    doc = client.get(f"/api/s/{edit}").json()["document"]
    r = client.get(f"/api/s/{view}/export.bvh", params={"fps": 30, "start": 1.5})
    assert r.status_code == 200, r.text
    assert "attachment" in r.headers["content-disposition"]
    assert r.headers["content-disposition"].endswith('.bvh"')
    text = r.text
    # the same poses as the pipeline run on the take's calibrated frames
    t, v = _calibrated_frames(client, view, doc["active_take"])
    source = take_source(doc, t, v)
    frames = export_frames(source, 30, 1.5)
    n = frames.count
    assert n == int((t[-1] - t[0] - 1.5) * 30) + 1 > 100
    assert f"Frames: {n}\n" in text and "Frame Time: 0.033333333333\n" in text
    R = np.concatenate([c.R for c in iter_poses(source, frames)])
    _, keys = read_clip(r.content, "take.bvh")
    arm = keys.joints.index("RightArm")
    got = keys.rotations()[:, arm] @ _rest(keys, arm)
    cos = np.clip(np.sum(got[..., 0] * R[:, arm, :, 0], axis=-1), -1, 1)
    assert np.degrees(np.arccos(cos)).max() < 0.05
    # the wave really moves the arm
    assert np.ptp(np.degrees(np.arccos(np.clip(R[:, arm, 2, 0], -1, 1)))) > 20

    for fmt, magic in (("glb", b"glTF"), ("csv", b"t,Hips.px")):
        r = client.get(f"/api/s/{view}/export.{fmt}")
        assert r.status_code == 200 and r.content.startswith(magic), r.text[:200]

    # import our BVH back (edit link): mapped by name onto the session's bones
    r = client.post(f"/api/s/{edit}/clips", params={"name": "wave.bvh"}, content=text.encode())
    assert r.status_code == 201, r.text
    clip = r.json()["clip"]
    assert clip["format"] == "bvh" and clip["frames"] == n and clip["fps"] == 30
    bones = [b["name"] for b in doc["rig"]["bones"]]
    assert clip["bone_map"] == {humanoid_name(b): b for b in bones}  # torso <-> Spine, ...
    assert r.headers["ETag"] == f'"{r.json()["version"]}"'
    session = client.get(f"/api/s/{view}").json()
    assert [c["id"] for c in session["document"]["clips"]] == [clip["id"]]
    # it plays the same poses: every mapped bone within 0.05 degrees on every frame
    bones = [b["name"] for b in doc["rig"]["bones"]]
    _, keys = read_clip(text.encode(), "wave.bvh")
    Rc, driven = rig_rotations(keys, clip["bone_map"], bones, np.arange(n) / 30)
    rig_R = source.rig_pose(frames.times(0, frames.count))
    assert driven.all()
    err = np.degrees(
        np.arccos(
            np.clip((np.trace(np.swapaxes(Rc, -1, -2) @ rig_R, axis1=-2, axis2=-1) - 1) / 2, -1, 1)
        )
    )
    assert err.max() < 0.05
    # the keys for the viewport, and the clip exported again
    k = client.get(f"/api/s/{view}/clips/{clip['id']}").json()
    assert len(k["quat_xyzw"]) == n * len(clip["joints"]) * 4
    again = client.get(f"/api/s/{view}/export.bvh", params={"clip": clip["id"], "fps": 30})
    assert again.status_code == 200 and f"Frames: {n}\n" in again.text
    # a view link cannot delete; an edit link can
    assert client.delete(f"/api/s/{view}/clips/{clip['id']}").status_code == 403
    assert client.delete(f"/api/s/{edit}/clips/{clip['id']}").status_code == 204
    assert client.get(f"/api/s/{view}/clips/{clip['id']}").status_code == 404
    assert client.get(f"/api/s/{view}").json()["document"]["clips"] == []


def _rest(keys, j):
    from accmocap.export.skeleton import rest_limb_frame

    return rest_limb_frame(keys.rest_dir_m[j])


GOOD = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT RightArm
  {
    OFFSET -18 140 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET -30 0 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 90 0 0 0 0 10 0 0
0 90 0 0 0 0 20 0 0
"""


@pytest.mark.parametrize(
    "body, says",
    [
        (b"RIFF....WAVEfmt ", "neither BVH nor glTF"),
        (GOOD.replace("0 90 0 0 0 0 20 0 0\n", "").encode(), "truncated: 1 of its 2 frames"),
        (GOOD.replace("10 0 0\n", "nan 0 0\n").encode(), "NaN"),
        (
            GOOD.replace("0 90 0 0 0 0 20 0 0", "0 90 0 0 0 0 20 0").encode(),
            "frame 2 has 8 numbers where the joints declare 9 channels",
        ),
        (
            GOOD.replace(
                "}\nMOTION", "}\nROOT Prop\n{\n OFFSET 0 0 0\n CHANNELS 0\n}\nMOTION"
            ).encode(),
            "2 skeletons",
        ),
        (b'{"asset": {"version": "2.0"}, "nodes": [{"name": "a"}]}', "no animation"),
    ],
)
def test_files_that_cannot_be_used_are_refused_and_change_nothing(client, ws, body, says):
    made = ws.post("/sessions", json={"document": {"name": "s"}}).json()
    r = client.post(f"/api/s/{made['edit_token']}/clips", content=body)
    assert r.status_code == 422 and says in r.json()["detail"], r.text
    session = client.get(f"/api/s/{made['edit_token']}").json()
    assert session["version"] == 1 and session["document"]["clips"] == []


def test_a_good_file_imports_and_a_view_link_cannot_import(client, ws):
    made = ws.post("/sessions", json={"document": {"name": "s"}}).json()
    assert (
        client.post(f"/api/s/{made['view_token']}/clips", content=GOOD.encode()).status_code == 403
    )
    r = client.post(f"/api/s/{made['edit_token']}/clips", content=GOOD.encode())
    assert r.status_code == 201, r.text
    clip = r.json()["clip"]
    # centimetres (1.7 units would be metres; 170 is cm) and 30 fps from its Frame Time
    assert clip["fps"] == pytest.approx(30.0, abs=1e-3) and clip["frames"] == 2


def test_export_errors_are_one_sentence(client, demo):
    view = demo["view_token"]
    assert client.get(f"/api/s/{view}/export.bvh", params={"take": "nope"}).status_code == 404
    r = client.get(f"/api/s/{view}/export.bvh", params={"start": 50, "end": 10})
    assert r.status_code == 422 and "empty" in r.json()["detail"]
    assert client.get(f"/api/s/{view}/export.fbx").status_code in (404, 422)
    assert client.get(f"/api/s/{view}/export.bvh", params={"fps": 0}).status_code == 422
