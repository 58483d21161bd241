"""A standard tus client (tus-js-client under Node) uploads, is cut off halfway, and resumes.

Runs when Node and tus-js-client are installed (the web's or the root's node_modules);
otherwise skips, saying so."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
from pathlib import Path

import httpx
import pytest
from tests.conftest import new_workspace

REPO = Path(__file__).resolve().parents[3]

SCRIPT = r"""
const tus = require("tus-js-client");
const fs = require("fs");
const [,, endpoint, file] = process.argv;
const size = fs.statSync(file).size;
let aborted = false, recording = null;
function start(url) {
  return new Promise((resolve, reject) => {
    const up = new tus.Upload(fs.createReadStream(file), {
      endpoint, uploadUrl: url, chunkSize: 64 * 1024, uploadSize: size,
      metadata: { filename: "field.wav" }, retryDelays: [0, 200, 500],
      onProgress(sent) {
        if (!aborted && sent > size / 2) {
          aborted = true;
          up.abort().then(() => resolve({ url: up.url }));
        }
      },
      onAfterResponse(req, res) {
        recording = res.getHeader("Accmocap-Recording-Id") || recording;
      },
      onSuccess() { resolve({ url: up.url }); },
      onError: reject,
    });
    up.start();
  });
}
(async () => {
  const first = await start(null);
  await start(first.url);
  console.log(JSON.stringify({ url: first.url, recording }));
})().catch((e) => { console.error(e.message); process.exit(1); });
"""


def _tus_js_client() -> str | None:
    import os

    extra = [Path(p) for p in os.environ.get("NODE_PATH", "").split(os.pathsep) if p]
    for base in (*extra, REPO / "web" / "node_modules", REPO / "node_modules"):
        if (base / "tus-js-client" / "package.json").is_file():
            return str(base)
    return None


@pytest.mark.skipif(
    shutil.which("node") is None or _tus_js_client() is None,
    reason="needs node and tus-js-client (in web/node_modules, or on NODE_PATH)",
)
def test_tus_js_client_resumes(start_server, tmp_path, board_wav):
    import json
    import os

    server = start_server(tmp_path / "data", worker=False)
    with httpx.Client(base_url=server.url) as http:
        ws = new_workspace(http)
    script = tmp_path / "upload.js"
    script.write_text(SCRIPT)
    out = subprocess.run(
        ["node", str(script), server.url + ws.url("/uploads"), str(board_wav)],
        check=False,
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "NODE_PATH": _tus_js_client()},
    )
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["recording"]
    audio = httpx.get(server.url + ws.url(f"/recordings/{result['recording']}/audio")).content
    assert hashlib.sha256(audio).digest() == hashlib.sha256(board_wav.read_bytes()).digest()
    log = server.log()
    assert (
        log.count("HEAD /api/w/<redacted>/uploads/") >= 1
    )  # the second start asked for the offset
