"""The hub: relays validated messages to the participant's worker (inputs stamped with the receive time),
pings and hands the round-trip time and clock offset on, forwards the worker's messages in order, and lets a
second browser on the same link take the session over (the first is told and closed, its worker stopped).

The worker process is replaced by the test's end of a pipe, so no session runs."""

from __future__ import annotations

import json
import multiprocessing as mp
import time

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

import coadapt_study.serve.hub as hub_module
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.serve.app import ServeSettings, build_app
from coadapt_study.serve.hub import TAKEN_OVER, Hub
from coadapt_study.serve.tokens import TokenStore

ORIGIN = {"origin": "http://testserver"}
HELLO = {"type": "hello", "user_agent": "test", "pad_id": "pad", "rumble": True, "t_client_ms": 1.0}


class FakeProc:
    def __init__(self) -> None:
        self.alive = True

    def join(self, timeout: float | None = None) -> None:
        self.alive = False

    def is_alive(self) -> bool:
        return self.alive

    def terminate(self) -> None:
        self.alive = False


@pytest.fixture()
def rig(tmp_path, monkeypatch):
    workers: list = []

    def fake_start(spec, browser):
        ours, theirs = mp.Pipe(duplex=True)
        workers.append((spec, browser, theirs))
        return FakeProc(), ours

    monkeypatch.setattr(hub_module, "start_worker", fake_start)
    link = TokenStore(tmp_path).invite("P21")
    online = shipped_protocol().online
    hub = Hub(tmp_path, None, (), ping_interval_ms=100)
    client = TestClient(build_app(ServeSettings(data=tmp_path, online=online), hub=hub))
    return client, hub, link, workers


def _recv(conn, kind: str, timeout: float = 5.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if conn.poll(0.05):
            msg = conn.recv()
            if msg[0] == kind:
                return msg
    raise AssertionError(f"no {kind!r} reached the worker")


def test_inputs_reach_the_worker_stamped_and_pongs_give_it_the_round_trip(rig) -> None:
    client, _, link, workers = rig
    with client.websocket_connect(f"/s/{link}/ws", headers=ORIGIN) as ws:
        ws.send_text(json.dumps(HELLO))
        ping = json.loads(ws.receive_text())
        assert ping["type"] == "ping"
        ((spec, browser, worker),) = workers
        assert spec.participant == "P21" and browser["pad_id"] == "pad"
        before = time.time() * 1000.0
        ws.send_text(json.dumps({"type": "input", "seq": 1, "t_client_ms": before, "axis": -0.5}))
        _, fields = _recv(worker, "input")
        assert fields["axis"] == -0.5 and before <= fields["recv_ms"] <= time.time() * 1000.0
        ws.send_text(
            json.dumps({"type": "pong", "id": ping["id"], "t_client_ms": ping["t_server_ms"] + 5000.0})
        )
        _, rtt, offset = _recv(worker, "clock")
        assert 0.0 <= rtt < 5000.0 and offset == pytest.approx(5000.0 - rtt / 2.0, abs=1.0)
        worker.send(("send", {"type": "page", "page_id": "consent"}))
        worker.send(("send", {"type": "rumble", "strong": 0.5, "weak": 0.5, "duration_ms": 100}))
        got = [json.loads(ws.receive_text()) for _ in range(6)]
        kinds = [m["type"] for m in got if m["type"] != "ping"]
        assert kinds[:2] == ["page", "rumble"]


def test_a_second_browser_takes_the_session_over_and_the_first_is_told(rig) -> None:
    client, hub, link, workers = rig
    with client.websocket_connect(f"/s/{link}/ws", headers=ORIGIN) as first:
        first.send_text(json.dumps(HELLO))
        first.receive_text()
        with client.websocket_connect(f"/s/{link}/ws", headers=ORIGIN) as second:
            second.send_text(json.dumps(HELLO))
            told = []
            with pytest.raises(WebSocketDisconnect) as info:
                while True:
                    told.append(json.loads(first.receive_text()))
            assert info.value.code == TAKEN_OVER
            assert any(m["type"] == "notice" and m["kind"] == "replaced" for m in told)
            assert _recv(workers[0][2], "stop")[1] == "another browser took the session over"
            second.receive_text()
            assert len(workers) == 2 and list(hub.live) == ["P21"]
