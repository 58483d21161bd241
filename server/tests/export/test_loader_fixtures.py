"""fixtures/export (read by the three.js loader tests) is what the exporter writes today."""

from __future__ import annotations

import sys

from takes import REPO


def test_fixtures_are_current(tmp_path):
    sys.path.insert(0, str(REPO / "fixtures"))
    from make_export import OUT, build

    build(tmp_path)
    for name in (
        "take.bvh",
        "take.glb",
        "poses.json",
        "retimed.bvh",
        "retimed.glb",
        "retimed_poses.json",
    ):
        assert (tmp_path / name).read_bytes() == (OUT / name).read_bytes(), (
            f"fixtures/export/{name} is stale: run `.venv/bin/python fixtures/make_export.py`"
        )
