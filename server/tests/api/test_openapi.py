"""The OpenAPI spec is the contract with the web (its TypeScript types are generated from
shared/openapi.json): the committed file must be what the app serves, and requests made up
from the spec never get a 500."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import schemathesis
from accmocap.api.app import create_app
from accmocap.commands.openapi import REGENERATE, spec_json
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given
from hypothesis import settings as hyp_settings

COMMITTED = Path(__file__).resolve().parents[3] / "shared" / "openapi.json"


@schemathesis.serializer("application/offset+octet-stream")
def _tus_chunk(ctx, value) -> bytes:
    # tus PATCH bodies are raw bytes, like application/octet-stream
    return value.data if hasattr(value, "data") else bytes(str(value), "utf-8")


def test_committed_spec_is_current():
    assert COMMITTED.is_file(), f"shared/openapi.json is missing: run `{REGENERATE}`"
    assert json.loads(COMMITTED.read_text()) == json.loads(spec_json()), (
        f"shared/openapi.json is stale: run `{REGENERATE}`, then regenerate the web's types"
    )


def test_served_spec_is_the_generated_one(client):
    served = client.get("/api/openapi.json").json()
    assert served == json.loads(spec_json())
    assert {
        "/api/health",
        "/api/w/{workspace_token}/recordings",
        "/api/w/{workspace_token}/uploads",
        "/api/s/{token}",
    } <= set(served["paths"])


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def api_schema(request, tmp_path_factory):
    import uuid

    from accmocap.settings import Settings

    data = tmp_path_factory.mktemp("fuzz")
    url, pg, name = None, None, None
    if request.param == "postgresql":
        pg = request.getfixturevalue("postgres_server")
        name = f"fuzz_{uuid.uuid4().hex[:12]}"
        with pg.admin() as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        url = pg.url(name)
    settings = Settings(
        data_dir=data,
        database_url=url,
        in_process_worker=False,
        max_upload_bytes=1 << 20,
        allowed_hosts=["testserver", "localhost", "127.0.0.1"],
    )
    app = create_app(settings)
    with TestClient(app):  # runs the lifespan: database, blobs
        yield schemathesis.openapi.from_asgi("/api/openapi.json", app)
    if pg is not None:
        with pg.admin() as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def _operations():
    spec = json.loads(spec_json())
    return [(m.upper(), path) for path, ops in spec["paths"].items() for m in ops]


@pytest.mark.parametrize("method, path", _operations())
def test_no_request_from_the_spec_gets_a_500(api_schema, method, path):
    """Property-based requests (schemathesis strategies, run by hypothesis) per operation."""
    operation = (
        api_schema[path][method].ok()
        if hasattr(api_schema[path][method], "ok")
        else (api_schema[path][method])
    )

    @given(case=operation.as_strategy())
    @hyp_settings(
        max_examples=15, deadline=None, database=None, suppress_health_check=list(HealthCheck)
    )
    def check(case):
        response = case.call()
        where = f"{case.method} {case.formatted_path}"
        assert response.status_code < 500, f"{where}: {response.text}"
        if 400 <= response.status_code < 500 and case.method.upper() != "HEAD":
            assert response.headers["content-type"][0].startswith("application/json"), where
            assert isinstance(response.json()["detail"], str), where

    check()
