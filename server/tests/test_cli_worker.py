"""`accmocap worker` pointed at a folder that holds no server database (a mistyped --data)
says so and stops, instead of making an empty database and waiting on it for ever."""

from __future__ import annotations

import os
import subprocess
import sys


def test_a_worker_on_a_folder_without_the_servers_database_is_one_sentence(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DATABASE_URL", "ACCMOCAP_DATA_DIR")}
    missing = tmp_path / "dta"
    p = subprocess.run(
        [sys.executable, "-m", "accmocap.cli", "worker", "--data", str(missing), "--once"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env=env,
    )
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "no server database in" in lines[0] and "--data" in lines[0]
    assert not missing.exists()  # nothing made there
