"""The app's routes and its guard on the socket: links, paths, Origin, message size, schema and rate.

The hub is replaced by one that records what it is given and starts no worker, so these tests check the
app alone (the browser test runs the real hub and workers)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.serve.app import ServeSettings, build_app
from coadapt_study.serve.messages import POLICY_VIOLATION, Input, Pong
from coadapt_study.serve.tokens import AdminToken, TokenStore

ORIGIN = {"origin": "http://testserver"}
HELLO = {"type": "hello", "user_agent": "test", "pad_id": "pad", "rumble": True, "t_client_ms": 1.0}


class RecordingHub:
    """Stands in for the hub: records attachments, messages and detachments."""

    def __init__(self) -> None:
        self.live: dict[str, object] = {}
        self.attached: list[str] = []
        self.messages: list[tuple[str, object]] = []
        self.detached: list[tuple[str, str]] = []

    async def attach(self, live, hello) -> None:
        self.live[live.participant] = live
        self.attached.append(live.participant)

    async def detach(self, live, reason: str, close_code: int | None = None) -> None:
        self.live.pop(live.participant, None)
        self.detached.append((live.participant, reason))

    def from_browser(self, live, msg) -> None:
        self.messages.append((live.participant, msg))

    async def close_all(self) -> None:
        return None


@pytest.fixture()
def setup(tmp_path: Path):
    store = TokenStore(tmp_path)
    links = {pid: store.invite(pid) for pid in ("P21", "P22")}
    hub = RecordingHub()
    admin = AdminToken()
    settings = ServeSettings(data=tmp_path, online=shipped_protocol().online, admin=admin)
    client = TestClient(build_app(settings, hub=hub))
    return client, hub, links, admin


def _closed_with(ws, code: int) -> None:
    with pytest.raises(WebSocketDisconnect) as info:
        for _ in range(1000):
            ws.receive_text()
    assert info.value.code == code


def test_healthz_says_ok_and_a_current_link_gets_the_page(setup) -> None:
    client, _, links, _ = setup
    assert client.get("/healthz").text == "ok"
    page = client.get(f"/s/{links['P21']}")
    assert page.status_code == 200 and "/static/app.js" in page.text
    assert page.headers["referrer-policy"] == "no-referrer" and "script-src 'self'" in page.headers[
        "content-security-policy"]  # fmt: skip
    assert "http" not in client.get("/static/app.js").text.split("location.host")[0].lower().replace(
        "https:", "").replace("http:", "")  # fmt: skip


@pytest.mark.parametrize(
    "path",
    [
        "/s/" + "A" * 43,  # well-formed, never issued
        "/s/short",
        "/s/../../etc/passwd",
        "/s/%2e%2e%2f%2e%2e%2fetc%2fpasswd",
        "/static/../server.py",
        "/static/%2e%2e%2fserver.py",
        "/static/index.html.bak",
        "/participants.csv",
        "/_online/tokens.jsonl",
        "/admin",
        "/admin/sessions",
    ],
)
def test_made_up_links_traversal_and_unlisted_paths_get_no_200(setup, path: str) -> None:
    client, *_ = setup
    assert client.get(path).status_code in (403, 404)


def test_the_admin_dashboard_needs_its_token(setup) -> None:
    client, _, _, admin = setup
    assert client.get("/admin?token=" + "x" * 43).status_code == 403
    assert client.get("/admin", params={"token": admin.token}).status_code == 200
    r = client.get("/admin/sessions", headers={"authorization": f"Bearer {admin.token}"})
    assert r.json() == {"live": []}


def test_a_reinvited_participants_old_link_opens_nothing(setup, tmp_path) -> None:
    client, _, links, _ = setup
    TokenStore(tmp_path).invite("P21")
    assert client.get(f"/s/{links['P21']}").status_code == 404


def test_a_made_up_token_or_a_foreign_origin_is_refused_on_the_socket(setup) -> None:
    client, hub, links, _ = setup
    for path, headers in ((f"/s/{'A' * 43}/ws", ORIGIN), (f"/s/{links['P21']}/ws", {"origin": "https://evil.example"}),
                          (f"/s/{links['P21']}/ws", {})):  # fmt: skip
        with pytest.raises(WebSocketDisconnect) as info, client.websocket_connect(path, headers=headers):
            pass
        assert info.value.code == POLICY_VIOLATION
    assert hub.attached == []


def test_each_link_opens_its_own_participants_session_only(setup) -> None:
    client, hub, links, _ = setup
    with client.websocket_connect(f"/s/{links['P22']}/ws", headers=ORIGIN) as ws:
        ws.send_text(json.dumps(HELLO))
        ws.send_text(json.dumps({"type": "input", "seq": 1, "t_client_ms": 2.0, "axis": -0.5}))
        ws.send_text(json.dumps({"type": "pong", "id": 1, "t_client_ms": 3.0}))
    assert hub.attached == ["P22"]
    assert [(p, type(m)) for p, m in hub.messages] == [("P22", Input), ("P22", Pong)]


@pytest.mark.parametrize(
    "message",
    [
        "not json",
        json.dumps({"type": "input", "seq": 1, "t_client_ms": 2.0, "axis": 7.0}),  # out of range
        json.dumps({"type": "input", "seq": 1, "t_client_ms": 2.0, "axis": 0.0, "extra": 1}),
        json.dumps({"type": "menu", "action": "click", "target": "../../etc"}),
        json.dumps({"type": "eval", "code": "import os"}),
        json.dumps(
            {"type": "hello", "user_agent": "x" * 600, "pad_id": "", "rumble": False, "t_client_ms": 1}
        ),
    ],
)
def test_a_malformed_message_closes_only_that_socket_with_1008(setup, message: str) -> None:
    client, hub, links, _ = setup
    with client.websocket_connect(f"/s/{links['P21']}/ws", headers=ORIGIN) as ws:
        ws.send_text(json.dumps(HELLO))
        ws.send_text(message)
        _closed_with(ws, POLICY_VIOLATION)
    assert hub.detached and hub.detached[-1][0] == "P21" and "policy violation" in hub.detached[-1][1]
    # the server goes on: another participant connects and is relayed
    with client.websocket_connect(f"/s/{links['P22']}/ws", headers=ORIGIN) as ws:
        ws.send_text(json.dumps(HELLO))
        ws.send_text(json.dumps({"type": "pong", "id": 1, "t_client_ms": 3.0}))
    assert hub.messages[-1][0] == "P22"


def test_an_oversized_message_closes_the_socket_with_1008(setup) -> None:
    client, hub, links, _ = setup
    limit = shipped_protocol().online.max_message_bytes
    with client.websocket_connect(f"/s/{links['P21']}/ws", headers=ORIGIN) as ws:
        ws.send_text(json.dumps(HELLO))
        ws.send_text(json.dumps({"type": "menu", "action": "text", "text": "a" * 200}) + " " * limit)
        _closed_with(ws, POLICY_VIOLATION)
    assert hub.messages == []


def test_the_first_message_must_be_hello(setup) -> None:
    client, hub, links, _ = setup
    with client.websocket_connect(f"/s/{links['P21']}/ws", headers=ORIGIN) as ws:
        ws.send_text(json.dumps({"type": "pong", "id": 1, "t_client_ms": 3.0}))
        _closed_with(ws, POLICY_VIOLATION)
    assert hub.attached == []


def test_a_flood_beyond_the_rate_bound_closes_the_socket_with_1008(setup) -> None:
    client, hub, links, _ = setup
    rate = shipped_protocol().online.max_messages_per_s
    with client.websocket_connect(f"/s/{links['P21']}/ws", headers=ORIGIN) as ws:
        ws.send_text(json.dumps(HELLO))
        for k in range(3 * rate):
            ws.send_text(json.dumps({"type": "pong", "id": k, "t_client_ms": 3.0}))
        _closed_with(ws, POLICY_VIOLATION)
    relayed = len(hub.messages)
    assert rate // 2 < relayed < 2 * rate, relayed  # the burst allowance and its refill, then closed
    assert "messages per second" in hub.detached[-1][1]
