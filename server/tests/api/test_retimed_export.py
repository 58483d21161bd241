"""A retimed clip exports on the take's clock (issue 14 item 3): through the API, a clip with a
time map (what the peak timeline writes) comes out as a BVH with the take's duration at the rate
asked for, each frame the clip's pose at warp(t); a clip with only a retiming's pairs comes out
the same way through the warp drawn between them; real Blender imports the retimed file."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np
import pytest
from accmocap.clips import read_clip

EXPORT_TESTS = Path(__file__).parent.parent / "export"
sys.path.insert(0, str(EXPORT_TESTS))


def _blender_pose(path: Path, tmp_path: Path) -> dict:
    """server/tests/export/conftest.py blender_pose (a conftest is not importable by name)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("export_conftest", EXPORT_TESTS / "conftest.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.blender_pose(path, tmp_path)


@pytest.fixture(params=["sqlite"])
def db_url(request, tmp_path):  # the storage is covered elsewhere; the retiming is new here
    return None


@pytest.fixture
def demo(ws, worker):
    made = ws.post("/demo", json={}).json()
    while worker.run_once():
        pass
    return made


def _angles_deg(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    cos = (np.trace(np.swapaxes(Ra, -1, -2) @ Rb, axis1=-2, axis2=-1) - 1) / 2
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def _put(client, token: str, change) -> None:
    got = client.get(f"/api/s/{token}").json()
    doc = got["document"]
    change(doc)
    r = client.put(
        f"/api/s/{token}", json={"document": doc}, headers={"If-Match": f'"{got["version"]}"'}
    )
    assert r.status_code == 200, r.text


def _clip_of_the_take(client, demo):
    """The demo's take exported at 60 fps and imported back as a clip: (view link, edit link,
    take id, the clip's entry, its keys, the take's frame times)."""
    view, edit = demo["view_token"], demo["edit_token"]
    take = client.get(f"/api/s/{edit}").json()["document"]["active_take"]
    plain = client.get(f"/api/s/{view}/export.bvh", params={"fps": 60}).content
    clip = client.post(f"/api/s/{edit}/clips", params={"name": "c.bvh"}, content=plain).json()[
        "clip"
    ]
    _, keys = read_clip(plain, "c.bvh")
    csv = client.get(f"/api/s/{view}/recordings/{take}/frames.csv", params={"calibrated": 1}).text
    t = np.loadtxt(io.StringIO(csv), delimiter=",", skiprows=1)[:, 0]
    return view, edit, take, clip, keys, t


def test_a_retimed_clip_exports_on_the_takes_clock(client, demo, tmp_path):
    view, edit = demo["view_token"], demo["edit_token"]
    doc = client.get(f"/api/s/{edit}").json()["document"]
    take = doc["active_take"]
    csv = client.get(f"/api/s/{view}/recordings/{take}/frames.csv", params={"calibrated": 1}).text
    t = np.loadtxt(io.StringIO(csv), delimiter=",", skiprows=1)[:, 0]
    t0, take_s = float(t[0]), float(t[-1] - t[0])

    # the clip: the take itself at 60 fps (a motion that really moves), imported back
    plain = client.get(f"/api/s/{view}/export.bvh", params={"fps": 60}).content
    r = client.post(f"/api/s/{edit}/clips", params={"name": "slow.bvh"}, content=plain)
    assert r.status_code == 201, r.text
    clip = r.json()["clip"]
    _, keys = read_clip(plain, "slow.bvh")
    W = keys.rotations()  # (frames, joints, 3, 3): the clip at its own 60 fps
    assert keys.frames == clip["frames"] > 300

    # a time map that starts slow and speeds up: sampled at 30 fps on the take's clock, each
    # sample landing on one of the clip's own frames (so the expected pose is that frame)
    fps = 30
    n = int(np.floor(take_s * fps + 1e-6)) + 1
    u = np.arange(n) / (n - 1)
    frame = np.round((keys.frames - 1) * u**1.6).astype(int)
    assert np.all(np.diff(frame) >= 0) and np.ptp(np.diff(frame)) >= 2  # really not uniform
    take_t = (t0 + np.arange(n) / fps).tolist()
    source_t = (frame / keys.fps).tolist()

    def with_map(d):
        for c in d["clips"]:
            if c["id"] == clip["id"]:
                c["time_map"] = {
                    "take": take,
                    "method": "smooth",
                    "take_t": take_t,
                    "source_t": source_t,
                }

    _put(client, edit, with_map)
    r = client.get(f"/api/s/{view}/export.bvh", params={"clip": clip["id"], "fps": fps})
    assert r.status_code == 200, r.text
    text = r.text
    # the take's duration at the rate asked for, not the clip's
    assert f"Frames: {n}\n" in text and "Frame Time: 0.033333333333\n" in text
    assert n != keys.frames
    _, got = read_clip(r.content, "retimed.bvh")
    assert got.frames == n
    err = _angles_deg(got.rotations(), W[frame])
    assert err.max() < 0.05, f"worst frame {np.unravel_index(np.argmax(err), err.shape)}"
    # and it differs from the clip played on its own clock (the map did something)
    assert _angles_deg(got.rotations(), W[: min(n, keys.frames)][:n]).max() > 5

    # real Blender reads the retimed BVH: the frame count and rate exact
    path = tmp_path / "retimed.bvh"
    path.write_bytes(r.content)
    seen = _blender_pose(path, tmp_path)
    assert int(seen["keys"]) == n
    assert float(seen["fps"]) == pytest.approx(fps, abs=1e-6)

    # GLB and CSV retimed the same way: the CSV's rows are the take's clock from the map's start
    r = client.get(f"/api/s/{view}/export.csv", params={"clip": clip["id"], "fps": fps})
    rows = np.loadtxt(io.StringIO(r.text), delimiter=",", skiprows=1)
    assert rows.shape[0] == n
    r = client.get(f"/api/s/{view}/export.glb", params={"clip": clip["id"], "fps": fps})
    assert r.status_code == 200 and r.content.startswith(b"glTF")


def test_a_clip_with_pairs_but_no_time_map_exports_through_the_linear_warp(client, demo):
    view, edit, take, clip, keys, t = _clip_of_the_take(client, demo)
    W = keys.rotations()
    take_s = float(t[-1] - t[0])
    # two pairs on the export's 30 fps grid, landing on clip frames: the clip's first third
    # played over the take's first half
    k1, k2 = 60, int(take_s * 30 * 0.75)
    f1, f2 = keys.frames // 3, (2 * keys.frames) // 3
    pairs = [
        {"take_t": float(t[0]) + k1 / 30, "source_t": f1 / keys.fps, "pinned": True},
        {"take_t": float(t[0]) + k2 / 30, "source_t": f2 / keys.fps, "pinned": False},
    ]

    def with_pairs(d):
        d["retiming"] = [{"clip": clip["id"], "take": take, "pairs": pairs, "method": "linear"}]

    _put(client, edit, with_pairs)
    r = client.get(f"/api/s/{view}/export.bvh", params={"clip": clip["id"], "fps": 30})
    assert r.status_code == 200, r.text
    n = int(np.floor(take_s * 30 + 1e-6)) + 1
    assert f"Frames: {n}\n" in r.text
    _, got = read_clip(r.content, "r.bvh")
    R = got.rotations()
    assert _angles_deg(R[0], W[0]).max() < 0.05  # the ends pinned
    assert _angles_deg(R[k1], W[f1]).max() < 0.05  # through each pair
    assert _angles_deg(R[k2], W[f2]).max() < 0.05
    assert _angles_deg(R[-1], W[-1]).max() < 0.05


def test_a_retiming_with_a_span_exports_exactly_the_span(client, demo):
    """The span handles on the page's take track (Retiming start_s/end_s): the warp's ends are
    pinned to them, not to the take's first and last frame, so the retimed export starts at the
    span's start with the clip's first frame and ends at the span's end with its last."""
    view, edit, take, clip, keys, t = _clip_of_the_take(client, demo)
    W = keys.rotations()
    take_s = float(t[-1] - t[0])
    # a span of whole 30 fps frames well inside the take, and one pair in it
    k_start, k_len = 45, int(take_s * 30 * 0.5)
    start, end = float(t[0]) + k_start / 30, float(t[0]) + (k_start + k_len) / 30
    assert end < float(t[-1]) - 1.0
    f1 = keys.frames // 2
    pair = {"take_t": start + (k_len // 3) / 30, "source_t": f1 / keys.fps, "pinned": True}
    outside = {"take_t": float(t[0]) + 0.5, "source_t": 0.2, "pinned": True}  # before the span

    def with_span(d):
        d["retiming"] = [
            {
                "clip": clip["id"],
                "take": take,
                "pairs": [outside, pair],
                "method": "linear",
                "start_s": start,
                "end_s": end,
            }
        ]

    _put(client, edit, with_span)
    saved = client.get(f"/api/s/{edit}").json()["document"]["retiming"][0]
    assert (saved["start_s"], saved["end_s"]) == (start, end)  # kept in the document
    r = client.get(f"/api/s/{view}/export.bvh", params={"clip": clip["id"], "fps": 30})
    assert r.status_code == 200, r.text
    n = k_len + 1  # exactly the span's frames at 30 fps, not the take's
    assert f"Frames: {n}\n" in r.text
    _, got = read_clip(r.content, "r.bvh")
    R = got.rotations()
    assert _angles_deg(R[0], W[0]).max() < 0.05  # the clip's first frame at the span's start
    assert _angles_deg(R[k_len // 3], W[f1]).max() < 0.05  # through the pair inside
    assert _angles_deg(R[-1], W[-1]).max() < 0.05  # its last at the span's end
    rows = np.loadtxt(
        io.StringIO(
            client.get(f"/api/s/{view}/export.csv", params={"clip": clip["id"], "fps": 30}).text
        ),
        delimiter=",",
        skiprows=1,
    )
    assert rows.shape[0] == n


def test_a_span_that_ends_before_it_starts_is_refused(client, demo):
    edit = demo["edit_token"]
    got = client.get(f"/api/s/{edit}").json()
    doc = got["document"]
    doc["retiming"] = [{"clip": "c", "take": doc["active_take"], "start_s": 5.0, "end_s": 4.0}]
    r = client.put(
        f"/api/s/{edit}", json={"document": doc}, headers={"If-Match": f'"{got["version"]}"'}
    )
    assert r.status_code == 422
    assert "the warp span must end after it starts" in r.text
    doc["retiming"][0]["end_s"] = None
    r = client.put(
        f"/api/s/{edit}", json={"document": doc}, headers={"If-Match": f'"{got["version"]}"'}
    )
    assert r.status_code == 422
    assert "the warp span needs both its ends, or neither" in r.text


def _validate_gltf(path: Path) -> dict:
    """server/tests/export/conftest.py validate_gltf (the Khronos validator)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("export_conftest", EXPORT_TESTS / "conftest.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.validate_gltf(path)


def _blender_turns(seen: dict) -> np.ndarray:
    """Per frame and bone, Blender's rotation of the bone from its rest (frames, bones, 3, 3)."""
    rest = seen["rest"][:, :3, :3]
    return seen["posed"][:, :, :3, :3] @ np.linalg.inv(rest)[None]


@pytest.mark.parametrize("fmt", ["bvh", "glb"])
def test_a_span_limited_retimed_export_opens_in_blender_on_the_span(client, demo, tmp_path, fmt):
    """Issue 14: a retiming whose span is a part of the take (the page's span handles), exported
    as BVH and GLB and imported into real Blender (File > Import, its defaults): the frame range
    is the span at the export's rate, the first frame shows the clip's first pose and the last
    its last, and the GLB passes the Khronos validator. The clip's own poses are what Blender
    makes of the clip's file itself (the take's 60 fps export) at its first and last frame."""
    view, edit = demo["view_token"], demo["edit_token"]
    doc = client.get(f"/api/s/{edit}").json()["document"]
    take = doc["active_take"]
    plain = client.get(f"/api/s/{view}/export.{fmt}", params={"fps": 60}).content
    bvh = (
        plain
        if fmt == "bvh"
        else client.get(f"/api/s/{view}/export.bvh", params={"fps": 60}).content
    )
    clip = client.post(f"/api/s/{edit}/clips", params={"name": "c.bvh"}, content=bvh).json()["clip"]
    csv = client.get(f"/api/s/{view}/recordings/{take}/frames.csv", params={"calibrated": 1}).text
    t = np.loadtxt(io.StringIO(csv), delimiter=",", skiprows=1)[:, 0]
    take_s = float(t[-1] - t[0])
    fps = 30
    k_start, k_len = 75, int(take_s * fps * 0.4)  # whole frames, well inside the take
    start, end = float(t[0]) + k_start / fps, float(t[0]) + (k_start + k_len) / fps
    assert end < float(t[-1]) - 1.0
    pair = {"take_t": start + k_len / (2 * fps), "source_t": 0.3 * clip["duration_s"]}

    def with_span(d):
        d["retiming"] = [
            {
                "clip": clip["id"],
                "take": take,
                "pairs": [{**pair, "pinned": True}],
                "method": "smooth",
                "start_s": start,
                "end_s": end,
            }
        ]

    _put(client, edit, with_span)
    r = client.get(f"/api/s/{view}/export.{fmt}", params={"clip": clip["id"], "fps": fps})
    assert r.status_code == 200, r.text
    retimed = tmp_path / f"retimed.{fmt}"
    retimed.write_bytes(r.content)
    own = tmp_path / f"clip.{fmt}"
    own.write_bytes(plain)
    if fmt == "glb":
        report = _validate_gltf(retimed)
        assert (report["numErrors"], report["numWarnings"]) == (0, 0), report["messages"]

    seen = _blender_pose(retimed, tmp_path)
    n = k_len + 1  # the span's frames at 30 fps, not the take's
    assert int(seen["keys"]) == n
    assert float(seen["fps"]) == pytest.approx(fps, abs=1e-6)
    np.testing.assert_allclose(seen["key_frames"] - seen["key_frames"][0], np.arange(n), atol=1e-3)
    if fmt == "bvh":
        # the importer keys frames frame_start .. frame_start + n - 1 and sets the scene's end
        # one past the last key (io_anim_bvh: frame_end = frame_start + frame count)
        first = int(seen["frame_start"])
        assert (seen["key_frames"][0], seen["key_frames"][-1]) == (first, first + n - 1)
        assert int(seen["frame_end"]) == first + n
    else:  # glTF's importer keys frames 0 .. n - 1 at the scene's rate (it leaves the range)
        assert (seen["key_frames"][0], seen["key_frames"][-1]) == (0, n - 1)

    ref = _blender_pose(own, tmp_path)
    assert list(seen["names"]) == list(ref["names"])
    got, want = _blender_turns(seen), _blender_turns(ref)
    assert want.shape[0] == clip["frames"] > n  # the clip plays slower than the span: its frames
    for f_got, f_want in ((0, 0), (n - 1, want.shape[0] - 1)):
        err = _angles_deg(got[f_got], want[f_want])
        assert err.max() < 0.5, f"frame {f_got}: worst bone {seen['names'][np.argmax(err)]}"
    # and the middle is the clip retimed, not the clip from its start (the warp did something)
    assert _angles_deg(got[n // 2], want[n // 2]).max() > 5


def test_a_dtw_retiming_still_aligning_is_not_exported_with_its_stand_in(client, demo):
    """The page saves a dtw edit at once with a linear stand-in map (method "linear", no inputs
    hash) and the dtw map when it arrives: an export in between would carry the stand-in's
    timing under the dtw name, so it is refused with a sentence until the dtw map is saved."""
    view, edit, take, clip, keys, t = _clip_of_the_take(client, demo)
    t0, t1 = float(t[0]), float(t[-1])
    pairs = [{"take_t": t0 + 2.0, "source_t": keys.duration_s / 3, "pinned": True}]

    def saved(map_method):
        def change(d):
            d["retiming"] = [{"clip": clip["id"], "take": take, "pairs": pairs, "method": "dtw"}]
            for c in d["clips"]:
                if c["id"] == clip["id"]:
                    c["time_map"] = {
                        "take": take,
                        "method": map_method,
                        "take_t": [t0, t0 + 2.0, t1],
                        "source_t": [0.0, keys.duration_s / 3, keys.duration_s],
                    }

        return change

    _put(client, edit, saved("linear"))  # the stand-in
    r = client.get(f"/api/s/{view}/export.bvh", params={"clip": clip["id"], "fps": 30})
    assert r.status_code == 409
    assert "dtw alignment has not been saved yet" in r.json()["detail"]
    _put(client, edit, saved("dtw"))  # the dtw map arrived
    r = client.get(f"/api/s/{view}/export.bvh", params={"clip": clip["id"], "fps": 30})
    assert r.status_code == 200, r.text
    assert f"Frames: {int(np.floor((t1 - t0) * 30 + 1e-6)) + 1}\n" in r.text
