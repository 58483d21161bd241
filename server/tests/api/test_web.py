"""The web app at /: built files as they are, client routes fall back to index.html, the API
keeps JSON 404s, and without a build a plain page says how to make one."""

from __future__ import annotations

import pytest
from accmocap.api.app import create_app
from fastapi.testclient import TestClient


@pytest.fixture
def web_client(settings, tmp_path):
    dist = tmp_path / "dist"
    (dist / "assets").mkdir(parents=True)
    (dist / "index.html").write_text("<!doctype html><title>accmocap</title><div id=root>")
    (dist / "assets" / "app-1234.js").write_text("console.log('hi')")
    (tmp_path / "secret.txt").write_text("outside")
    settings.web_dist = dist
    with TestClient(create_app(settings)) as c:
        yield c


def test_files_and_client_routes(web_client):
    js = web_client.get("/assets/app-1234.js")
    assert js.status_code == 200 and js.text == "console.log('hi')"
    assert "immutable" in js.headers["cache-control"]
    for route in ("/", "/capture", "/s/some-token", "/recordings/abc/edit"):
        r = web_client.get(route)
        assert r.status_code == 200 and "id=root" in r.text, route
        assert r.headers["referrer-policy"] == "no-referrer"


def test_no_escape_from_dist(web_client):
    for path in ("/../secret.txt", "/%2e%2e/secret.txt", "/assets/../../secret.txt"):
        assert "outside" not in web_client.get(path).text


def test_api_paths_never_fall_back(web_client):
    r = web_client.get("/api/no-such-thing")
    assert r.status_code == 404 and r.headers["content-type"] == "application/json"


def test_without_a_build_the_page_says_make_web_build(settings, tmp_path):
    settings.web_dist = tmp_path / "missing"
    with TestClient(create_app(settings)) as c:
        r = c.get("/")
    assert r.status_code == 200 and "make web-build" in r.text


def test_health(client):
    r = client.get("/api/health")
    assert r.status_code == 200
    body = r.json()
    assert body["status"] == "ok" and body["database"] in ("sqlite", "postgresql")
    assert body["queued_jobs"] == 0
