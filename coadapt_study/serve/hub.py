"""The live sessions of a server: one browser per link, one worker process per live session.

The :class:`Hub` lives on the app's event loop and only relays: validated browser messages to the
participant's worker, the worker's messages (pages, scene states, rumble) to the browser through one
ordered outbox per connection. It pings every connection (``online.ping_interval_ms``), measures the
round-trip time and the page clock's offset (NTP-style: the offset of the ping with the smallest round
trip among the last :data:`OFFSET_WINDOW`, re-estimated with every pong) and hands both to the worker.

A second browser on the same link **takes over**: the first is told ("this session was opened in another
window") and closed, its worker is stopped (the episode in flight is redone), and a new worker resumes.
Taking over, rather than refusing, lets a participant whose connection dropped silently come straight
back (a refused reload would wait for the dead socket's timeout); the link is the credential either way.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from coadapt_study.serve.messages import Hello, Input, Menu, Pong
from coadapt_study.serve.worker import WorkerSpec, start_worker

log = logging.getLogger("coadapt.serve")

#: Pongs whose round trip the offset estimate looks back over.
OFFSET_WINDOW = 8
#: Scene states queued for a slow browser beyond which older ones are dropped (pages and rumble never).
MAX_QUEUED_SCENES = 25
#: Seconds a stopped worker gets to release the participant before it is terminated.
STOP_GRACE_S = 10.0
#: WebSocket close code telling a browser that another window took the session over.
TAKEN_OVER = 4001


def now_ms() -> float:
    """The server clock, ms since the epoch (the one every recorded time uses)."""
    return time.time() * 1000.0


@dataclass
class Live:
    """One browser connection and its worker."""

    participant: str
    send_json: Any  # async (str) -> None
    close: Any  # async (code, reason) -> None
    outbox: asyncio.Queue = field(default_factory=asyncio.Queue)
    proc: Any = None
    conn: Connection | None = None
    connected_at: float = field(default_factory=time.monotonic)
    rtt_ms: float = float("nan")
    offset_ms: float = 0.0
    pings: dict[int, float] = field(default_factory=dict)
    recent: deque = field(default_factory=lambda: deque(maxlen=OFFSET_WINDOW))
    rtts: deque = field(default_factory=lambda: deque(maxlen=2000))
    status: dict[str, Any] = field(default_factory=dict)
    scenes_sent: int = 0
    rtf: float = float("nan")
    _episode_start: tuple[float, float] | None = None
    exited: asyncio.Event = field(default_factory=asyncio.Event)
    summary: dict[str, Any] = field(default_factory=dict)
    tasks: list[asyncio.Task] = field(default_factory=list)

    def row(self) -> dict[str, Any]:
        """The dashboard's line for this session."""
        return {
            "participant": self.participant,
            "page": self.status.get("page", ""),
            "task": self.status.get("task", ""),
            "episode": self.status.get("episode", 0),
            "rtt_ms": None if self.rtt_ms != self.rtt_ms else round(self.rtt_ms, 1),
            "rtf": None if self.rtf != self.rtf else round(self.rtf, 3),
            "connected_s": round(time.monotonic() - self.connected_at, 1),
        }


class Hub:
    """The live sessions (see the module docstring).

    Args:
        data, protocol_path, overrides: what every worker runs.
        ping_interval_ms: ``online.ping_interval_ms``.
        speed: wall-clock pacing factor of the workers (1 = real time).
        starter: starts a session's worker and returns it with the app's end of its connection: a local
            process (:func:`~.worker.start_worker`, the default) or a Ray actor
            (:class:`~.ray_worker.RayWorkers`).
    """

    def __init__(
        self,
        data: Path,
        protocol_path: Path | None,
        overrides: tuple[str, ...],
        ping_interval_ms: int,
        speed: float = 1.0,
        starter: Callable[[WorkerSpec, dict[str, Any]], tuple[Any, Connection]] | None = None,
    ) -> None:
        self.data = Path(data)
        self.protocol_path = protocol_path
        self.overrides = overrides
        self.ping_s = ping_interval_ms / 1000.0
        self.speed = speed
        self.starter = starter
        self.live: dict[str, Live] = {}
        self.finished: list[dict[str, Any]] = []

    # -- connections -----------------------------------------------------------------------------------
    async def attach(self, live: Live, hello: Hello) -> None:
        """Start ``live``'s worker (taking the link over from an earlier browser) and its relay tasks."""
        old = self.live.get(live.participant)
        if old is not None:
            log.info("%s: a second browser took the session over", live.participant)
            await self._send_now(
                old,
                {
                    "type": "notice",
                    "kind": "replaced",
                    "text": "This session was opened in another window; this one is closed.",
                },
            )
            await self.detach(old, "another browser took the session over", close_code=TAKEN_OVER)
        self.live[live.participant] = live
        spec = WorkerSpec(live.participant, self.data, self.protocol_path, self.overrides, self.speed)
        loop, starter = asyncio.get_running_loop(), self.starter or start_worker
        live.proc, live.conn = await loop.run_in_executor(None, starter, spec, hello.model_dump())
        loop.add_reader(live.conn.fileno(), self._from_worker, live)
        live.tasks = [asyncio.create_task(self._sender(live)), asyncio.create_task(self._pinger(live))]

    async def detach(self, live: Live, reason: str, close_code: int | None = None) -> None:
        """Stop ``live``'s worker and relay (the browser left, or another took over)."""
        if self.live.get(live.participant) is live:
            del self.live[live.participant]
        current = asyncio.current_task()
        for task in live.tasks:
            if task is not current:
                task.cancel()
        if close_code is not None:
            with contextlib.suppress(Exception):
                await live.close(close_code, reason[:120])
        if live.conn is not None and live.proc is not None:
            with contextlib.suppress(OSError, ValueError):
                live.conn.send(("stop", reason))
            await asyncio.get_running_loop().run_in_executor(None, _join, live.proc)
            with contextlib.suppress(OSError, ValueError):
                asyncio.get_running_loop().remove_reader(live.conn.fileno())
                live.conn.close()
        if live.summary:
            self.finished.append(live.summary)

    async def close_all(self) -> None:
        """Stop every worker (server shutdown)."""
        for live in list(self.live.values()):
            await self.detach(live, "the server is shutting down", close_code=1001)

    # -- browser -> worker -----------------------------------------------------------------------------
    def from_browser(self, live: Live, msg: Hello | Input | Menu | Pong) -> None:
        """Relay one validated message (inputs stamped with the server's receive time)."""
        if isinstance(msg, Pong):
            self._pong(live, msg)
        elif isinstance(msg, Input):
            self._to_worker(live, ("input", {**msg.model_dump(), "recv_ms": now_ms()}))
        elif isinstance(msg, Menu):
            self._to_worker(live, ("menu", msg.model_dump(mode="json")))
        elif isinstance(msg, Hello):
            self._to_worker(live, ("hello", msg.model_dump()))

    def _to_worker(self, live: Live, item: tuple) -> None:
        if live.conn is not None:
            with contextlib.suppress(OSError, ValueError):
                live.conn.send(item)

    def _pong(self, live: Live, msg: Pong) -> None:
        sent = live.pings.pop(msg.id, None)
        if sent is None:
            return
        received = now_ms()
        rtt = received - sent
        live.recent.append((rtt, msg.t_client_ms - (sent + received) / 2.0))
        live.rtt_ms = rtt
        live.rtts.append(rtt)
        live.offset_ms = min(live.recent)[1]
        self._to_worker(live, ("clock", rtt, live.offset_ms))

    # -- worker -> browser -----------------------------------------------------------------------------
    def _from_worker(self, live: Live) -> None:
        conn = live.conn
        try:
            while conn is not None and conn.poll():
                kind, body = conn.recv()
                if kind == "send":
                    self._queue(live, body)
                elif kind == "exit":
                    live.summary = {**body, "rtt_ms": list(live.rtts)}
                    live.exited.set()
        except (EOFError, OSError):
            asyncio.get_running_loop().remove_reader(conn.fileno())
            live.exited.set()
            if live.summary.get("status") in (None, "left"):
                return
        if live.exited.is_set() and self.live.get(live.participant) is live:
            live.outbox.put_nowait(None)  # the sender closes the socket after the last message

    def _queue(self, live: Live, message: dict[str, Any]) -> None:
        kind = message.get("type")
        if kind == "page":
            live.status["page"] = message.get("page_id", "")
        elif kind == "scene":
            self._track_scene(live, message)
            if live.outbox.qsize() > MAX_QUEUED_SCENES:
                return  # a slow browser gets fewer states, never stale ones in a growing queue
        live.outbox.put_nowait(message)

    def _track_scene(self, live: Live, message: dict[str, Any]) -> None:
        state = message["state"]
        live.status["task"], live.status["episode"] = state["task"], state["episode"]
        live.scenes_sent += 1
        if state["prompt"] != "Episode running":
            live._episode_start = None
            return
        wall, sim = time.monotonic(), float(message.get("t", 0.0))
        if live._episode_start is None or sim < live._episode_start[1]:
            live._episode_start = (wall, sim)
        elif wall > live._episode_start[0] + 0.5:
            live.rtf = (sim - live._episode_start[1]) / (wall - live._episode_start[0])

    async def _sender(self, live: Live) -> None:
        while True:
            message = await live.outbox.get()
            if message is None:
                await self.detach(live, "the session ended", close_code=1000)
                return
            try:
                await live.send_json(json.dumps(message, separators=(",", ":")))
            except Exception:  # the socket is gone; the receive loop detaches
                return

    async def _send_now(self, live: Live, message: dict[str, Any]) -> None:
        with contextlib.suppress(Exception):
            await live.send_json(json.dumps(message))

    async def _pinger(self, live: Live) -> None:
        n = 0
        while True:
            n += 1
            t = now_ms()
            live.pings = {k: v for k, v in live.pings.items() if t - v < 30_000}
            live.pings[n] = t
            live.outbox.put_nowait({"type": "ping", "id": n, "t_server_ms": t})
            await asyncio.sleep(self.ping_s)


def _join(proc: Any) -> None:
    proc.join(STOP_GRACE_S)
    if proc.is_alive():
        proc.terminate()
        proc.join(STOP_GRACE_S)
