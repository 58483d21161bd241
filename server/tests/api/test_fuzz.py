"""Fuzzing (hypothesis): the tus headers, the WAV header check and the session document never
make anything but a 4xx with a sentence; and a stateful schemathesis run over the link flows
(workspace -> session -> edit/view links -> minted and revoked links), following the OpenAPI
links of the spec, sees no 500."""

from __future__ import annotations

import struct
import tempfile
from pathlib import Path

import pytest
import schemathesis
from accmocap.api import tus
from accmocap.api.app import create_app
from accmocap.api.audio_check import check_audio
from accmocap.api.errors import ApiError
from accmocap.errors import UserError
from accmocap.settings import Settings
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, Phase, given
from hypothesis import settings as hyp
from hypothesis import strategies as st
from tests.conftest import new_workspace


@schemathesis.serializer("application/offset+octet-stream")
def _tus_chunk(ctx, value) -> bytes:
    return value.data if hasattr(value, "data") else bytes(str(value), "utf-8")


FUZZ = hyp(max_examples=150, deadline=None, database=None, suppress_health_check=list(HealthCheck))
header_text = st.text(st.characters(min_codepoint=0, max_codepoint=255), max_size=60)


@pytest.fixture(scope="module")
def app_client(tmp_path_factory):
    settings = Settings(
        data_dir=tmp_path_factory.mktemp("fuzz"),
        in_process_worker=False,
        max_upload_bytes=1 << 20,
        allowed_hosts=["testserver", "localhost"],
    )
    with TestClient(create_app(settings)) as client:
        yield client


@FUZZ
@given(name=st.sampled_from(["Upload-Length", "Upload-Offset"]), raw=header_text)
def test_tus_numbers(name, raw):
    try:
        value = tus.parse_int(name, raw, required=True)
    except ApiError as exc:
        assert exc.status_code == 400 and name in exc.detail
    else:
        assert raw.isascii() and raw.isdigit() and value == int(raw)


@FUZZ
@given(raw=st.one_of(header_text, st.text(max_size=200)))
def test_tus_metadata(raw):
    try:
        meta = tus.parse_metadata(raw)
    except ApiError as exc:
        assert exc.status_code == 400 and exc.detail.startswith("Upload-Metadata")
    else:
        assert tus.parse_metadata(tus.format_metadata(meta)) == meta


@FUZZ
@given(length=header_text, meta=header_text)
def test_tus_creation_through_the_app(app_client, length, meta):
    ws = new_workspace(app_client)
    r = ws.post(
        "/uploads",
        headers={
            "Tus-Resumable": "1.0.0",
            "Upload-Length": length.encode("latin-1"),
            "Upload-Metadata": meta.encode("latin-1"),
        },
    )
    assert r.status_code in (201, 400, 413, 422), r.text
    if r.status_code != 201:
        assert isinstance(r.json()["detail"], str)


def _wav(channels: int, rate: int, bits: int, fmt_tag: int, data_size: int, body: bytes) -> bytes:
    block = channels * max(1, bits // 8)
    fmt = struct.pack(
        "<HHIIHH", fmt_tag, channels, rate, (rate * block) & 0xFFFFFFFF, block & 0xFFFF, bits
    )
    riff = 4 + 8 + len(fmt) + 8 + len(body)
    return (
        b"RIFF"
        + struct.pack("<I", riff & 0xFFFFFFFF)
        + b"WAVEfmt "
        + struct.pack("<I", len(fmt))
        + fmt
        + b"data"
        + struct.pack("<I", data_size & 0xFFFFFFFF)
        + body
    )


@FUZZ
@given(
    channels=st.integers(0, 65535),
    rate=st.integers(0, 2**32 - 1),
    bits=st.sampled_from([0, 1, 8, 12, 16, 24, 32, 64, 65535]),
    fmt_tag=st.sampled_from([0, 1, 2, 3, 6, 7, 0xFFFE, 0x1234]),
    data_size=st.one_of(st.just(0), st.just(0xFFFFFFFF), st.integers(0, 2**32 - 1)),
    body=st.binary(max_size=256),
    cut=st.integers(0, 80),
)
def test_wav_header_check(channels, rate, bits, fmt_tag, data_size, body, cut):
    data = _wav(channels, rate, bits, fmt_tag, data_size, body)
    data = data[: len(data) - cut] if cut else data
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "x.wav"
        path.write_bytes(data)
        try:
            info = check_audio(path)
        except UserError as exc:
            assert len(str(exc)) > 20
        else:
            assert info.channels == 2 and 8000 <= info.sample_rate_hz <= 384_000


json_leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=20),
)
json_doc = st.recursive(
    json_leaf,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=30,
)


@FUZZ
@given(extra=json_doc, name=st.text(max_size=300), depth=st.integers(0, 120))
def test_session_documents(app_client, extra, name, depth):
    ws = new_workspace(app_client)
    nested = extra
    for _ in range(depth):
        nested = [nested]
    r = ws.post("/sessions", json={"document": {"name": name, "extra": nested}})
    assert r.status_code in (201, 413, 422), r.text
    assert isinstance(r.json().get("detail", ""), str)
    if r.status_code == 201:  # what was stored can always be read back through its links
        made = r.json()
        for token in (made["edit_token"], made["view_token"]):
            assert app_client.get(f"/api/s/{token}").status_code == 200


@FUZZ
@given(
    text=st.text(st.characters(min_codepoint=0xD800, max_codepoint=0xDFFF), min_size=1, max_size=1)
)
def test_lone_surrogates_anywhere_are_422(app_client, text):
    import json

    ws = new_workspace(app_client)
    body = json.dumps({"document": {"name": "a" + text, text: 1}})  # \udxxx escapes
    r = ws.post("/sessions", content=body, headers={"Content-Type": "application/json"})
    assert r.status_code == 422 and "surrogate" in r.json()["detail"]


@pytest.fixture(scope="module")
def link_flows(tmp_path_factory):
    settings = Settings(
        data_dir=tmp_path_factory.mktemp("stateful"),
        in_process_worker=False,
        max_upload_bytes=1 << 20,
        allowed_hosts=["testserver", "localhost", "127.0.0.1"],
    )
    app = create_app(settings)
    with TestClient(app):
        schema = schemathesis.openapi.from_asgi("/api/openapi.json", app)
        yield schema.as_state_machine()


def test_stateful_link_flows_never_500(link_flows):
    calls: list[int] = []

    class LinkFlows(link_flows):  # type: ignore[misc, valid-type]
        def validate_response(self, response, case, **kwargs) -> None:
            calls.append(response.status_code)
            where = f"{case.method} {case.formatted_path}"
            assert response.status_code < 500, f"{where}: {response.text}"
            if 400 <= response.status_code < 500 and case.method.upper() != "HEAD":
                assert isinstance(response.json()["detail"], str), where

    LinkFlows.run(
        settings=hyp(
            max_examples=40,
            stateful_step_count=8,
            deadline=None,
            phases=[Phase.generate],  # tokens are random: a replay cannot repeat a run
            database=None,
            suppress_health_check=list(HealthCheck),
        )
    )
    assert len(calls) > 40
    assert sum(200 <= c < 300 for c in calls) > 10  # the flows got past their first step
