"""OpenAPI links between the capability flows (https://spec.openapis.org/oas/v3.1.0#link-object):
a new workspace's token opens its routes, a new session's tokens open the session's. They
document how one answer leads to the next, and drive the stateful schemathesis run."""

from __future__ import annotations

from typing import Any


def _ref(path: str, method: str) -> str:
    return "#/paths/" + path.replace("~", "~0").replace("/", "~1") + "/" + method


def _link(path: str, method: str, **parameters: str) -> dict[str, Any]:
    return {"operationRef": _ref(path, method), "parameters": parameters}


W = "/api/w/{workspace_token}"
S = "/api/s/{token}"

WORKSPACE_LINKS = {
    "ReadWorkspace": _link(W, "get", workspace_token="$response.body#/token"),
    "CreateSession": _link(f"{W}/sessions", "post", workspace_token="$response.body#/token"),
    "ListRecordings": _link(f"{W}/recordings", "get", workspace_token="$response.body#/token"),
    "ReadDemo": _link(f"{W}/demo", "get", workspace_token="$response.body#/token"),
    "CreateDemo": _link(f"{W}/demo", "post", workspace_token="$response.body#/token"),
    "ListSensors": _link(f"{W}/sensors", "get", workspace_token="$response.body#/token"),
}


def session_links(edit: str, view: str) -> dict[str, Any]:
    """Links from an answer that holds an edit and a view token (``$response.body#/...``)."""
    e, v = f"$response.body#/{edit}", f"$response.body#/{view}"
    return {
        "ReadByEditLink": _link(S, "get", token=e),
        "ReadByViewLink": _link(S, "get", token=v),
        "ReplaceByEditLink": _link(S, "put", token=e),
        "ReplaceByViewLink": _link(S, "put", token=v),
        "ListLinks": _link(f"{S}/links", "get", token=e),
        "MintLink": _link(f"{S}/links", "post", token=e),
        "MintLinkByViewLink": _link(f"{S}/links", "post", token=v),
        "SessionRecordings": _link(f"{S}/recordings", "get", token=v),
        "SessionBoards": _link(f"{S}/boards", "get", token=e),
        # what an edit link may add and change: its session's workspace (a view link: 403)
        "SessionWorkspaceRecordings": _link(f"{S}/workspace/recordings", "get", token=e),
        "SessionWorkspaceRecordingsByViewLink": _link(f"{S}/workspace/recordings", "get", token=v),
    }


MINTED_LINKS = {
    "ReadByMintedLink": _link(S, "get", token="$response.body#/token"),
    "RevokeMintedLink": _link(
        f"{S}/links/{{link_id}}",
        "delete",
        token="$request.path.token",
        link_id="$response.body#/id",
    ),
}
