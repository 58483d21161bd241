from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from takes import REPO, demo_document, synthetic_take

BLENDER_PY = REPO / ".venv-blender" / "bin" / "python"


@pytest.fixture
def take():
    from accmocap.export.pose import take_source

    doc = demo_document()
    t, v = synthetic_take(doc)
    return doc, t, v, take_source(doc, t, v)


def validate_gltf(path: Path) -> dict:
    """The Khronos glTF validator's report on a file (web/scripts/validate-gltf.mjs)."""
    out = subprocess.run(
        ["node", str(REPO / "web" / "scripts" / "validate-gltf.mjs"), str(path)],
        capture_output=True,
        text=True,
        check=True,
        cwd=REPO / "web",
    )
    return json.loads(out.stdout)


def blender_pose(path: Path, tmp_path: Path) -> dict:
    """What real Blender (bpy 4.5.17, pinned in requirements-blender.txt) makes of a file."""
    assert BLENDER_PY.exists(), "Blender's Python is missing: run `make setup` (.venv-blender)"
    out = tmp_path / f"{path.name}.blender.npz"
    subprocess.run(
        [str(BLENDER_PY), str(Path(__file__).parent / "blender_pose.py"), str(path), str(out)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    with np.load(out) as d:
        return {k: d[k] for k in d.files}
