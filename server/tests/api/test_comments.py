"""Timestamped comments: a view link adds them, an edit link deletes them, editors' saves keep
them and are never refused because someone commented."""

from __future__ import annotations

import pytest

DOC = {
    "version": 1,
    "name": "review take",
    "rig": {"bones": [{"name": "upper_arm_l", "length_m": 0.3}]},
    "twist_keys": [],
    "takes": [{"recording_id": "r1", "role": "motion"}],
}


@pytest.fixture
def session(ws):
    r = ws.post("/sessions", json={"document": DOC})
    assert r.status_code == 201
    return r.json()


def comment(client, token, **body):
    return client.post(f"/api/s/{token}/comments", json=body)


def test_a_viewer_comments_and_an_editor_sees_it(client, session):
    view, edit = session["view_token"], session["edit_token"]
    r = comment(client, view, t_s=12.5, text="elbow pops here", author="Ana")
    assert r.status_code == 201, r.text
    c = r.json()
    assert c["t_s"] == 12.5 and c["text"] == "elbow pops here" and c["author"] == "Ana"
    assert comment(client, view, t_s=3.0, text="nice start").json()["author"] is None
    listed = client.get(f"/api/s/{edit}/comments").json()["items"]
    assert [x["t_s"] for x in listed] == [3.0, 12.5]  # by time on the take
    doc = client.get(f"/api/s/{edit}").json()
    assert {x["text"] for x in doc["document"]["comments"]} == {"elbow pops here", "nice start"}
    # commenting is not an edit: the editors' ETag does not move
    assert doc["version"] == 1


def test_only_an_editor_deletes(client, session):
    view, edit = session["view_token"], session["edit_token"]
    cid = comment(client, view, t_s=1.0, text="x").json()["id"]
    r = client.delete(f"/api/s/{view}/comments/{cid}")
    assert r.status_code == 403 and "view link" in r.json()["detail"]
    assert client.delete(f"/api/s/{edit}/comments/{cid}").status_code == 204
    assert client.get(f"/api/s/{view}/comments").json()["items"] == []
    assert client.delete(f"/api/s/{edit}/comments/{cid}").status_code == 404


def test_an_editors_save_keeps_comments_and_is_not_refused(client, session):
    view, edit = session["view_token"], session["edit_token"]
    comment(client, view, t_s=2.0, text="look at the wrist")
    # the editor's copy predates the comment and has none: the save succeeds and keeps it
    r = client.put(
        f"/api/s/{edit}", json={"document": {**DOC, "name": "renamed"}}, headers={"If-Match": '"1"'}
    )
    assert r.status_code == 200, r.text
    assert r.json()["document"]["name"] == "renamed"
    assert [c["text"] for c in r.json()["document"]["comments"]] == ["look at the wrist"]


@pytest.mark.parametrize(
    "body",
    [
        {"t_s": 1.0, "text": ""},
        {"t_s": 1.0, "text": "x" * 2001},
        {"t_s": -1.0, "text": "before the take"},
        {"t_s": 1.0, "text": "bell\x07"},
        {"t_s": 1.0, "text": "ok", "author": "a" * 256},
        {"t_s": 1.0, "text": "ok", "id": "mine"},
    ],
)
def test_bad_comments_are_422(client, session, body):
    r = comment(client, session["view_token"], **body)
    assert r.status_code == 422


def test_unknown_link_is_404(client):
    assert comment(client, "nope" * 8, t_s=0, text="hi").status_code == 404
