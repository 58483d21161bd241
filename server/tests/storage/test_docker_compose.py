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
