"""A participant over the wire: the synthetic participant driving a web session through the WebSocket,
seeing only what a browser is sent.

:class:`SyntheticClient` opens the participant's link as the page does (``hello``, then answering pings)
and plays a person:

- on a ``page`` it makes one move, as the pad would (consent: ◀ then ✕; a Likert item: the first move
  selects the middle point, then ✕; a choice item: ✕ (the demo's optional items are left unanswered);
  free text: types ``fine``; the review: submit; the vibration check: "yes");
- on the start screen it asks the synthetic participant's device (the same
  :class:`~coadapt_study.human.synthetic.participant.SyntheticParticipant` as ``--device synthetic``)
  and presses ✕ when it confirms;
- during an episode it shows the device each ``scene`` (the percept: contact marker, its own input, the
  running dominance) and each ``rumble`` (the eq. 13 intensity), reads the device and sends its press as
  the right stick's axis (the inverse of the pad's shaping), one ``input`` per received state.

With ``uplink_delay_ms`` every message it sends leaves that much later (a slow network, all of its delay
on the way up): the pings then measure that round trip and the inputs arrive that late.

It measures what a browser would see: the scene states delivered per second and the real-time factor
(episode time advanced by the states over the wall time they took to arrive).
"""

from __future__ import annotations

import heapq
import itertools
import json
import math
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from websockets.sync.client import connect

from coadapt_study.display.state import PROMPT_RUNNING, PROMPT_START
from coadapt_study.human.devices.base import HumanDevice
from coadapt_study.human.percept import DisplayPercept
from coadapt_study.protocol.human import DeviceConfig
from coadapt_study.protocol.schema import Protocol


def stick_for_force(force_n: float, cfg: DeviceConfig) -> float:
    """The right stick's axis value (SDL sign) that the pad's shaping turns into ``force_n`` (N)."""
    ds = cfg.dualshock
    frac = min(1.0, max(0.0, force_n / cfg.force_max_n))
    u = 0.0 if frac <= 0.0 else ds.dead_zone + (1.0 - ds.dead_zone) * frac ** (1.0 / ds.response_exponent)
    return -u if ds.invert else u


@dataclass
class ClientStats:
    """What the client saw of one session."""

    scenes: int = 0
    running_scenes: int = 0
    running_wall_s: float = 0.0
    running_sim_s: float = 0.0
    pages: list[str] = field(default_factory=list)
    rumbles: int = 0
    end_text: str = ""
    close_code: int | None = None

    @property
    def rtf(self) -> float:
        """Real-time factor over the episodes: simulated time / wall time between the states' arrivals."""
        return self.running_sim_s / self.running_wall_s if self.running_wall_s > 0 else math.nan

    @property
    def fps(self) -> float:
        """Scene states delivered per second of episode."""
        return self.running_scenes / self.running_wall_s if self.running_wall_s > 0 else math.nan


def page_move(page: dict[str, Any]) -> dict[str, Any]:
    """The one move a person makes on ``page`` (see the module docstring)."""
    kind = page["kind"]
    if kind == "consent":
        return {"action": "confirm"} if page["focus"] == 0 else {"action": "left"}
    if kind == "item":
        if page["item_type"] == "likert" and page["selected"] is None:
            return {"action": "right"}
        if page["item_type"] == "free_text" and not page["answer_text"] and not page["optional"]:
            return {"action": "text", "text": "fine"}
        return {"action": "confirm"}
    if kind == "review":
        return {"action": "click", "target": "submit"}
    return {"action": "confirm"}


class SyntheticClient:
    """One synthetic participant on one link (see the module docstring).

    Args:
        url: the participant's link, ``BASE/s/<token>``.
        device: an unopened synthetic participant (``make_device("synthetic", ...)``).
        cfg: the pad's shaping (the protocol's ``human.device``), to turn its press into a stick value.
        tick_s: the agent tick, s (episode time from the scene's simulation time).
        uplink_delay_ms: every sent message leaves this much later, ms (0: at once).
    """

    def __init__(
        self, url: str, device: HumanDevice, cfg: DeviceConfig, tick_s: float, uplink_delay_ms: float = 0.0
    ) -> None:
        base, _, token = url.rpartition("/s/")
        self.origin = base
        self.ws_url = base.replace("http", "ws", 1) + f"/s/{token}/ws"
        self.device = device
        self.cfg = cfg
        self.tick_s = tick_s
        self.stats = ClientStats()
        self._seq = 0
        self._task = 0
        self._last: tuple[float, float] | None = None
        self.delay_s = uplink_delay_ms / 1000.0
        self._due: list[tuple[float, int, str]] = []
        self._order = itertools.count()
        self._wake = threading.Condition()
        self._ws: Any = None

    def _send(self, text: str) -> None:
        if self.delay_s <= 0.0:
            self._ws.send(text)
            return
        with self._wake:
            heapq.heappush(self._due, (time.monotonic() + self.delay_s, next(self._order), text))
            self._wake.notify()

    def _sender(self) -> None:
        """Sends the delayed messages when they are due, in order (until the socket closes)."""
        while self._ws is not None:
            with self._wake:
                now = time.monotonic()
                if not self._due or self._due[0][0] > now:
                    self._wake.wait(0.002 if self._due else 0.05)
                    continue
                _, _, text = heapq.heappop(self._due)
            try:
                self._ws.send(text)
            except Exception:  # the socket closed: nothing more to send
                return

    def _input(self, ws: Any, force_n: float, confirm: bool = False, end_early: bool = False) -> None:
        self._seq += 1
        self._send(
            json.dumps(
                {
                    "type": "input",
                    "seq": self._seq,
                    "t_client_ms": time.time() * 1000.0,
                    "axis": stick_for_force(force_n, self.cfg),
                    "confirm": confirm,
                    "end_early": end_early,
                }
            )
        )

    def _scene(self, ws: Any, msg: dict[str, Any]) -> None:
        state = msg["state"]
        self.stats.scenes += 1
        task = int(state["task"].split(":")[0].split()[-1]) if state["task"] else 0
        if task and task != self._task:
            self._task = task
            self.device.begin_task(task)
        if state["prompt"] == PROMPT_START:
            self._last = None
            cmd = self.device.read()
            self._input(ws, 0.0, confirm=cmd.confirm)
        elif state["prompt"] == PROMPT_RUNNING:
            now, sim = time.monotonic(), float(msg["t"])
            if self._last is not None and sim > self._last[1]:
                self.stats.running_wall_s += now - self._last[0]
                self.stats.running_sim_s += sim - self._last[1]
                self.stats.running_scenes += 1
            self._last = (now, sim)
            percept = DisplayPercept(
                contact=bool(state["contact"]),
                human_force_n=float(state["human_force_n"]),
                dominance=float(state["dominance"] if state["dominance"] is not None else 0.5),
                t_s=sim,
                step=round(sim / self.tick_s),
            )
            self.device.observe(percept)
            cmd = self.device.read()
            self._input(ws, cmd.force_n, end_early=cmd.end_early)
        else:
            self._last = None

    def run(self, timeout_s: float = 3600.0) -> ClientStats:
        """Take part until the session ends (or ``timeout_s`` passes)."""
        self.device.open()
        deadline = time.monotonic() + timeout_s
        with connect(self.ws_url, origin=self.origin, max_size=2**22) as ws:  # type: ignore[arg-type]
            hello = {
                "type": "hello",
                "user_agent": "coadapt synthetic client",
                "pad_id": "synthetic",
                "rumble": True,
                "t_client_ms": time.time() * 1000.0,
            }
            ws.send(json.dumps(hello))
            self._ws = ws
            threading.Thread(target=self._sender, daemon=True, name="client-uplink").start()
            try:
                for raw in _messages(ws, deadline):
                    msg = json.loads(raw)
                    kind = msg["type"]
                    if kind == "ping":
                        pong = {"type": "pong", "id": msg["id"], "t_client_ms": time.time() * 1000.0}
                        self._send(json.dumps(pong))
                    elif kind == "page":
                        self.stats.pages.append(msg["page_id"])
                        self._send(json.dumps({"type": "menu", **page_move(msg)}))
                    elif kind == "scene":
                        self._scene(ws, msg)
                    elif kind == "rumble":
                        self.stats.rumbles += 1
                        self.device.send_feedback(min(1.0, max(0.0, float(msg.get("intensity", 0.0)))))
                    elif kind == "end":
                        self.stats.end_text = msg["text"]
                        break
            finally:
                self.stats.close_code = ws.close_code
                self._ws = None
        self.device.close()
        return self.stats


def _messages(ws: Any, deadline: float) -> Iterator[str]:
    from websockets.exceptions import ConnectionClosed

    while time.monotonic() < deadline:
        try:
            yield ws.recv(timeout=max(0.1, deadline - time.monotonic()))
        except (ConnectionClosed, TimeoutError):
            return


def synthetic_client(
    url: str, protocol: Protocol, persona: str = "", seed: int = 0, uplink_delay_ms: float = 0.0
) -> SyntheticClient:
    """A client for ``url`` with the synthetic participant ``persona`` (default persona) and ``seed``."""
    from coadapt_study.human.synthetic import make_synthetic_device

    spec = f"{persona}:{seed}" if persona else ""
    device = make_synthetic_device(spec, protocol.human.device, protocol.learning.tick_s)
    return SyntheticClient(url, device, protocol.human.device, protocol.learning.tick_s, uplink_delay_ms)


def run_synthetic_clients(links: list[tuple[str, str]], protocol: Protocol) -> Iterator[tuple[str, str]]:
    """Each ``(participant, link)`` taken part in by a synthetic participant, all at once (``coadapt serve
    --synthetic N``); yields ``(participant, one-line summary)`` as each finishes."""
    from concurrent.futures import ThreadPoolExecutor, as_completed

    with ThreadPoolExecutor(max(1, len(links))) as pool:
        futures = {
            pool.submit(synthetic_client(url, protocol, seed=k).run): pid
            for k, (pid, url) in enumerate(links)
        }
        for future in as_completed(futures):
            stats = future.result()
            yield (
                futures[future],
                (
                    f"{stats.end_text or 'ended'} (real-time factor {stats.rtf:.3f}, "
                    f"{stats.fps:.1f} scene states/s, {len(stats.pages)} pages)"
                ),
            )
