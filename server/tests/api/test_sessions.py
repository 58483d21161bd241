"""Sessions shared by link: edit and view tokens, If-Match for writes, revocation."""

from __future__ import annotations

import threading

import pytest
from accmocap.api.tokens import hash_token
from accmocap.storage.models import SessionLink

DOC = {
    "version": 1,
    "name": "dance take",
    "rig": {"bones": [{"name": "upper_arm_l", "length_m": 0.3}]},
    "twist_keys": [],
    "takes": [{"recording_id": "r1", "role": "motion"}],
}


@pytest.fixture
def session(ws):
    r = ws.post("/sessions", json={"document": DOC})
    assert r.status_code == 201
    return r.json()


def test_create_and_read_with_either_token(client, ws, session):
    assert len(session["edit_token"]) >= 22 and session["edit_token"] != session["view_token"]
    edit = client.get(f"/api/s/{session['edit_token']}")
    view = client.get(f"/api/s/{session['view_token']}")
    assert edit.status_code == view.status_code == 200
    assert edit.json()["access"] == "edit" and view.json()["access"] == "view"
    assert edit.json()["document"]["takes"] == [{"recording_id": "r1", "role": "motion"}]
    assert edit.headers["ETag"] == view.headers["ETag"] == '"1"'
    assert edit.headers["Referrer-Policy"] == "no-referrer"
    assert edit.headers["Cache-Control"] == "no-store"
    assert len(edit.json()["links"]) == 2 and view.json()["links"] is None
    # an edit link says which workspace the session is in (a page compares it with its own);
    # a view link does not
    assert edit.json()["workspace_id"] == ws.get("").json()["id"]
    assert view.json()["workspace_id"] is None


def test_tokens_are_stored_hashed(client, session):
    with client.app.state.sessions() as db:
        hashes = {link.token_hash for link in db.query(SessionLink)}
    assert hash_token(session["edit_token"]) in hashes
    assert session["edit_token"] not in hashes and session["view_token"] not in hashes


def put(client, token, doc, etag=None):
    headers = {"If-Match": etag} if etag else {}
    return client.put(f"/api/s/{token}", json={"document": doc}, headers=headers)


def test_write_needs_if_match_and_a_current_version(client, session):
    tok = session["edit_token"]
    assert put(client, tok, DOC).status_code == 428
    assert put(client, tok, DOC, '"7"').status_code == 412
    r = put(client, tok, {**DOC, "name": "renamed"}, '"1"')
    assert r.status_code == 200 and r.headers["ETag"] == '"2"' and r.json()["version"] == 2
    stale = put(client, tok, DOC, '"1"')
    assert stale.status_code == 412 and stale.headers["ETag"] == '"2"'
    assert "reload" in stale.json()["detail"]
    assert client.get(f"/api/s/{tok}").json()["document"]["name"] == "renamed"


def test_a_view_token_cannot_write(client, session):
    tok = session["view_token"]
    r = put(client, tok, {**DOC, "name": "vandal"}, '"1"')
    assert r.status_code == 403 and "view link" in r.json()["detail"]
    assert client.post(f"/api/s/{tok}/links", json={}).status_code == 403
    assert client.delete(f"/api/s/{tok}/links/{session['edit_link_id']}").status_code == 403
    assert client.get(f"/api/s/{tok}").json()["document"]["name"] == "dance take"


def test_two_concurrent_editors_one_wins_one_gets_412(client, session):
    tok = session["edit_token"]
    results: dict[str, int] = {}
    barrier = threading.Barrier(2)

    def edit(who: str) -> None:
        barrier.wait()
        results[who] = put(client, tok, {**DOC, "name": who}, '"1"').status_code

    threads = [threading.Thread(target=edit, args=(w,)) for w in ("alice", "bob")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(results.values()) == [200, 412]
    winner = next(w for w, code in results.items() if code == 200)
    loser = next(w for w, code in results.items() if code == 412)
    now = client.get(f"/api/s/{tok}")
    assert now.json()["document"]["name"] == winner and now.headers["ETag"] == '"2"'
    # the loser reloads and re-applies: nothing is lost
    assert put(client, tok, {**DOC, "name": f"{winner}+{loser}"}, '"2"').status_code == 200
    assert client.get(f"/api/s/{tok}").json()["document"]["name"] == f"{winner}+{loser}"


def test_mint_and_revoke_links(client, session):
    tok = session["edit_token"]
    minted = client.post(f"/api/s/{tok}/links", json={"label": "director"})
    assert minted.status_code == 201 and minted.json()["access"] == "view"
    new_tok = minted.json()["token"]
    assert client.get(f"/api/s/{new_tok}").json()["access"] == "view"
    listed = client.get(f"/api/s/{tok}/links").json()["items"]
    assert "token" not in listed[0] and len(listed) == 3
    assert client.delete(f"/api/s/{tok}/links/{minted.json()['id']}").status_code == 204
    gone = client.get(f"/api/s/{new_tok}")
    assert gone.status_code == 404 and gone.headers["Referrer-Policy"] == "no-referrer"
    assert client.delete(f"/api/s/{tok}/links/{minted.json()['id']}").status_code == 404
    # the original view link can be revoked too, the last edit link cannot
    assert client.delete(f"/api/s/{tok}/links/{session['view_link_id']}").status_code == 204
    assert client.get(f"/api/s/{session['view_token']}").status_code == 404
    last = client.delete(f"/api/s/{tok}/links/{session['edit_link_id']}")
    assert last.status_code == 409 and "last edit link" in last.json()["detail"]


def test_an_edit_link_can_revoke_another_edit_link(client, session):
    tok = session["edit_token"]
    second = client.post(f"/api/s/{tok}/links", json={"access": "edit"}).json()
    assert (
        client.delete(f"/api/s/{second['token']}/links/{session['edit_link_id']}").status_code
        == 204
    )
    assert client.get(f"/api/s/{tok}").status_code == 404


@pytest.mark.parametrize("token", ["nope", "x" * 500, "%00", "a.b"])
def test_unknown_tokens_are_404(client, token):
    r = client.get(f"/api/s/{token}")
    assert r.status_code == 404 and isinstance(r.json()["detail"], str)


def test_bad_documents_are_422(client, ws, session):
    assert ws.post("/sessions", json={"document": {"recordings": "r1"}}).status_code == 422
    assert (
        ws.post(
            "/sessions", content=b"{not json", headers={"Content-Type": "application/json"}
        ).status_code
        == 422
    )
    put = {"If-Match": '"1"', "Content-Type": "application/json"}
    r = client.put(
        f"/api/s/{session['edit_token']}",
        content=b'{"document": {"twist_keys": [{"bone": "a", "t_s": NaN, "twist_rad": 0}]}}',
        headers=put,
    )
    assert r.status_code == 422 and "twist_keys.0.t_s" in r.json()["detail"]  # NaN is not JSON
    # a typed document: an unknown key or a misspelt field is refused by name, never dropped
    r = client.put(
        f"/api/s/{session['edit_token']}", json={"document": {"twist_kyes": []}}, headers=put
    )
    assert r.status_code == 422 and "twist_kyes" in r.json()["detail"]


def test_an_edit_link_deletes_the_session_and_every_link_then_answers_404(client, session):
    """Issue 12 item 3: a session listed on /sessions can be deleted from the list."""
    view, edit = session["view_token"], session["edit_token"]
    assert client.delete(f"/api/s/{view}").status_code == 403  # a view link cannot
    assert client.get(f"/api/s/{edit}").status_code == 200
    r = client.delete(f"/api/s/{edit}")
    assert r.status_code == 204
    for tok in (edit, view):
        gone = client.get(f"/api/s/{tok}")
        assert gone.status_code == 404 and "unknown or was revoked" in gone.json()["detail"]
    with client.app.state.sessions() as db:
        from accmocap.storage.models import SessionLink, SessionRow
        from sqlalchemy import func, select

        assert db.scalar(select(func.count()).select_from(SessionRow)) == 0
        assert db.scalar(select(func.count()).select_from(SessionLink)) == 0
