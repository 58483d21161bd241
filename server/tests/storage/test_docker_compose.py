"""docker-compose.yml: the app, a decode worker and PostgreSQL, with volumes and health checks,
all on one DATABASE_URL and one blob volume."""

from __future__ import annotations

from pathlib import Path

import yaml

COMPOSE = Path(__file__).resolve().parents[3] / "docker-compose.yml"


def test_services_share_the_database_and_the_blobs():
    spec = yaml.safe_load(COMPOSE.read_text())
    services = spec["services"]
    assert set(services) == {"db", "app", "worker"}
    for name in ("db", "app", "worker"):
        assert "healthcheck" in services[name], name
    assert services["app"]["command"][:2] == ["accmocap", "serve"]
    assert "--no-worker" in services["app"]["command"]
    assert services["worker"]["command"] == ["accmocap", "worker"]
    urls = {services[n]["environment"]["DATABASE_URL"] for n in ("app", "worker")}
    assert len(urls) == 1 and next(iter(urls)).startswith("postgresql://")
    assert services["app"]["volumes"] == services["worker"]["volumes"] == ["blobs:/data"]
    assert set(spec["volumes"]) == {"pgdata", "blobs"}
    assert services["worker"]["depends_on"]["db"]["condition"] == "service_healthy"


def test_the_app_is_published_on_loopback_and_answers_loopback_names_by_default():
    import json
    import re

    app = yaml.safe_load(COMPOSE.read_text())["services"]["app"]
    (port,) = app["ports"]
    bind = re.fullmatch(r"\$\{ACCMOCAP_BIND:-([^}]+)\}:8000:8000", port)
    assert bind and bind.group(1) == "127.0.0.1"
    hosts = re.fullmatch(
        r"\$\{ACCMOCAP_ALLOWED_HOSTS:-(.+)\}", app["environment"]["ACCMOCAP_ALLOWED_HOSTS"]
    )
    assert hosts and json.loads(hosts.group(1)) == ["localhost", "127.0.0.1"]
