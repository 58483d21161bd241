"""The sessions of a workspace (issue 12 item 3): listed with name, takes and last change, the
last changed first, each with the workspace's own edit link; renamed and deleted from the list."""

from __future__ import annotations

import time


def _session(ws, name: str, takes: int = 0) -> dict:
    doc = {"name": name, "takes": [{"recording_id": f"{i:032x}"} for i in range(takes)]}
    r = ws.post("/sessions", json={"document": doc})
    assert r.status_code == 201, r.text
    return r.json()


def test_sessions_are_listed_last_changed_first_with_a_working_edit_link(client, ws):
    first = _session(ws, "Monday", takes=2)
    time.sleep(0.01)
    second = _session(ws, "Tuesday", takes=0)
    items = ws.get("/sessions").json()["items"]
    assert [(s["name"], s["takes"]) for s in items] == [("Tuesday", 0), ("Monday", 2)]
    # a change moves a session to the top
    doc = client.get(f"/api/s/{first['edit_token']}").json()["document"]
    time.sleep(0.01)
    r = client.put(
        f"/api/s/{first['edit_token']}",
        json={"document": doc | {"name": "Monday, again"}},
        headers={"If-Match": '"1"'},
    )
    assert r.status_code == 200, r.text
    items = ws.get("/sessions").json()["items"]
    assert [s["id"] for s in items] == [first["id"], second["id"]]
    assert items[0]["name"] == "Monday, again"
    assert items[0]["updated_at"] > items[1]["updated_at"]
    # the listed link opens the session for editing, and is the same on every listing
    link = items[0]["edit_token"]
    opened = client.get(f"/api/s/{link}").json()
    assert opened["access"] == "edit" and opened["document"]["name"] == "Monday, again"
    assert ws.get("/sessions").json()["items"][0]["edit_token"] == link
    # another workspace sees none of them, and its listed links differ
    other = client.post("/api/workspaces", json={"name": "other"}).json()["token"]
    assert client.get(f"/api/w/{other}/sessions").json()["items"] == []


def test_a_session_is_renamed_and_deleted_from_the_list(client, ws):
    made = _session(ws, "old name", takes=1)
    r = ws.patch(f"/sessions/{made['id']}", json={"name": "new name"})
    assert r.status_code == 200, r.text
    assert r.json()["name"] == "new name" and r.json()["takes"] == 1
    back = client.get(f"/api/s/{made['edit_token']}")
    assert back.json()["document"]["name"] == "new name"
    assert back.headers["ETag"] == '"2"'  # a new version: an editor on version 1 gets 412
    other = client.post("/api/workspaces", json={"name": "other"}).json()["token"]
    assert client.delete(f"/api/w/{other}/sessions/{made['id']}").status_code == 404
    assert ws.delete(f"/sessions/{made['id']}").status_code == 204
    assert ws.get("/sessions").json()["items"] == []
    assert client.get(f"/api/s/{made['edit_token']}").status_code == 404
    assert ws.patch(f"/sessions/{made['id']}", json={"name": "x"}).status_code == 404


def test_a_revoked_workspace_link_stays_revoked_until_the_owner_asks_for_a_new_one(client, ws):
    made = _session(ws, "s")
    listed = ws.get("/sessions").json()["items"][0]["edit_token"]
    links = client.get(f"/api/s/{made['edit_token']}/links").json()["items"]
    mine = next(link for link in links if link["label"] == "workspace")
    assert client.delete(f"/api/s/{made['edit_token']}/links/{mine['id']}").status_code == 204
    assert client.get(f"/api/s/{listed}").status_code == 404
    # listing (twice), renaming: the session is listed without a link, and the revoked one
    # stays dead
    for _ in range(2):
        item = ws.get("/sessions").json()["items"][0]
        assert item["id"] == made["id"] and item["edit_token"] is None
    renamed = ws.patch(f"/sessions/{made['id']}", json={"name": "renamed"}).json()
    assert renamed["edit_token"] is None
    assert client.get(f"/api/s/{listed}").status_code == 404
    live = client.get(f"/api/s/{made['edit_token']}/links").json()["items"]
    assert sum(1 for link in live if link["revoked_at"] is None) == 2  # the creator's two
    # the owner asks for one: a new token (not the revoked one), listed from then on
    r = ws.post(f"/sessions/{made['id']}/edit-link")
    assert r.status_code == 200, r.text
    fresh = r.json()["edit_token"]
    assert fresh and fresh != listed
    assert client.get(f"/api/s/{fresh}").json()["access"] == "edit"
    assert client.get(f"/api/s/{listed}").status_code == 404
    assert ws.get("/sessions").json()["items"][0]["edit_token"] == fresh
    # asking again while it is live hands out the same one, no new link
    assert ws.post(f"/sessions/{made['id']}/edit-link").json()["edit_token"] == fresh
    assert len(client.get(f"/api/s/{fresh}/links").json()["items"]) == 4
    # revoked again: the next one is newer still
    links = client.get(f"/api/s/{fresh}/links").json()["items"]
    second = next(link for link in links if link["label"] == "workspace" and not link["revoked_at"])
    assert client.delete(f"/api/s/{fresh}/links/{second['id']}").status_code == 204
    assert ws.get("/sessions").json()["items"][0]["edit_token"] is None
    third = ws.post(f"/sessions/{made['id']}/edit-link").json()["edit_token"]
    assert third not in (listed, fresh)
    assert client.get(f"/api/s/{third}").status_code == 200
    # another workspace cannot ask for one
    other = client.post("/api/workspaces", json={"name": "other"}).json()["token"]
    assert client.post(f"/api/w/{other}/sessions/{made['id']}/edit-link").status_code == 404
