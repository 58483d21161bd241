"""The listing routes and a board's profile change ask the database a fixed number of
questions, however many boards, takes or sessions there are (no query per row), on SQLite
and PostgreSQL: the statements are counted with SQLAlchemy's cursor events."""

from __future__ import annotations

import pytest
from sqlalchemy import event

WAV = {"Content-Type": "audio/wav"}
SERIALS = {f"s{k}": f"Q{k}" for k in range(1, 6)}
CAL = {"offset_fs": [0, 0, 0], "matrix_g_per_fs": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}


@pytest.fixture
def statements(client):
    """The SQL statements the app sends, as a list (cleared by the test around a request)."""
    seen: list[str] = []

    def record(conn, cursor, statement, parameters, context, executemany) -> None:
        seen.append(statement)

    engine = client.app.state.engine
    event.listen(engine, "before_cursor_execute", record)
    yield seen
    event.remove(engine, "before_cursor_execute", record)


def count(statements: list[str], request) -> int:
    statements.clear()
    r = request()
    assert r.status_code < 300, r.text
    return len(statements)


def _profile(name: str) -> dict:
    import json

    from accmocap.board_profile import boards_dir

    base = json.loads((boards_dir() / "accmocap-v1.json").read_text())
    base.pop("$schema", None)
    return base | {"name": name}


def test_the_boards_list_is_a_fixed_number_of_queries(client, ws, statements):
    for k in range(1, 6):
        ws.post(f"/sensors/Q{k}/range-calibration", json={"calibration": CAL})
    ws.post("/boards", json={"name": "one", "sensors": SERIALS, "profile": _profile("a")})
    one = count(statements, lambda: ws.get("/boards"))
    for i in range(5):
        serials = {p: f"{s}-{i}" for p, s in SERIALS.items()} if i % 2 else SERIALS
        ws.post("/boards", json={"name": f"b{i}", "sensors": serials, "profile": _profile(f"p{i}")})
    six = count(statements, lambda: ws.get("/boards"))
    assert six == one, statements
    listed = ws.get("/boards").json()["items"]
    assert len(listed) == 6
    # the batched answer is the one board's answer: calibrations where the serials have them
    calibrated = {
        b["name"]: [p["range_calibration_id"] is not None for p in b["positions"]] for b in listed
    }
    assert calibrated["one"] == [True] * 5 and calibrated["b1"] == [False] * 5
    assert all(b["profile"]["name"] for b in listed)


def test_the_boards_list_reads_each_sensors_newest_calibration_not_its_history(
    client, ws, statements
):
    """A sensor calibrated again and again: the boards list still asks one question for the
    calibrations and loads one row per serial (the newest), not every calibration it had."""
    from accmocap.storage.models import RangeCalibration

    loaded: list[int] = []

    def on_load(target, context) -> None:
        loaded.append(target.id)

    ws.post("/boards", json={"name": "one", "sensors": SERIALS})
    newest: dict[str, int] = {}

    def calibrate(times: int) -> None:
        for _ in range(times):
            for serial in SERIALS.values():
                r = ws.post(f"/sensors/{serial}/range-calibration", json={"calibration": CAL})
                assert r.status_code == 201, r.text
                newest[serial] = r.json()["id"]

    event.listen(RangeCalibration, "load", on_load)
    try:
        calibrate(1)
        loaded.clear()
        once = count(statements, lambda: ws.get("/boards"))
        assert len(loaded) == 5
        calibrate(7)  # eight calibrations a serial: posted within the same second, say
        loaded.clear()
        eight = count(statements, lambda: ws.get("/boards"))
        assert eight == once, statements
        assert sorted(loaded) == sorted(newest.values())  # five rows, not forty
    finally:
        event.remove(RangeCalibration, "load", on_load)
    board = ws.get("/boards").json()["items"][0]
    # the same answer as one sensor's own newest (latest_calibration's order: time, then id)
    assert [p["range_calibration_id"] for p in board["positions"]] == [
        newest[s] for s in SERIALS.values()
    ]
    for p in board["positions"]:
        own = ws.get(f"/sensors/{p['serial']}/range-calibration").json()
        assert own["id"] == p["range_calibration_id"]


def test_a_profile_change_reads_the_takes_jobs_in_one_query(
    client, ws, worker, statements, stereo_wav, tmp_path
):
    wav = stereo_wav(tmp_path / "noise.wav", seconds=0.5).read_bytes()  # refused by the decoder
    small = ws.post("/boards", json={"name": "small"}).json()
    big = ws.post("/boards", json={"name": "big"}).json()
    ids = {small["id"]: [], big["id"]: []}
    for board, n in ((small, 1), (big, 5)):
        for _ in range(n):
            r = ws.post("/recordings", params={"board": board["id"]}, content=wav, headers=WAV)
            ids[board["id"]].append(r.json()["id"])
    while worker.run_once():
        pass
    assert {ws.get(f"/recordings/{i}").json()["status"] for v in ids.values() for i in v} == {
        "failed"
    }

    def give_profile(board):
        return lambda: ws.patch(f"/boards/{board['id']}", json={"profile": _profile("new")})

    # one refused take and five: the same statements (one read of all the takes' jobs; the five
    # new jobs go in as one insert)
    n_big = count(statements, give_profile(big))
    big_statements = list(statements)
    n_small = count(statements, give_profile(small))
    assert n_big == n_small, "\n".join(s.split("\n")[0][:90] for s in big_statements)
    again = [ws.get(f"/recordings/{i}").json() for i in ids[big["id"]]]
    assert [r["status"] for r in again] == ["queued"] * 5
    assert {r["note"] for r in again} == {"decoding again with the board's new profile"}


def test_the_recordings_and_sessions_lists_are_a_fixed_number_of_queries(
    client, ws, statements, stereo_wav, tmp_path
):
    wav = stereo_wav(tmp_path / "noise.wav", seconds=0.5).read_bytes()
    board = ws.post("/boards", json={"name": "b", "sensors": SERIALS}).json()

    def add(n: int) -> None:
        for _ in range(n):
            rec = ws.post("/recordings", params={"board": board["id"]}, content=wav, headers=WAV)
            takes = [{"recording_id": rec.json()["id"]}]
            s = ws.post("/sessions", json={"document": {"takes": takes}})
            assert s.status_code == 201, s.text

    add(1)
    ws.get("/sessions")  # a session's first listing makes its workspace edit link
    paths = ("/recordings", "/sessions")
    first = [count(statements, lambda p=p: ws.get(p)) for p in paths]
    add(5)
    ws.get("/sessions")
    second = [count(statements, lambda p=p: ws.get(p)) for p in paths]
    assert second == first, statements
    assert ws.get("/recordings").json()["count"] == 6
    assert len(ws.get("/sessions").json()["items"]) == 6
