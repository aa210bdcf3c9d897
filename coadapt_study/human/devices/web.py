"""A participant's own pad in their browser (``coadapt serve``): the right stick and buttons arrive over a
WebSocket, the rumble leaves over it.

The page reads the Gamepad API at the agent rate and sends the right stick's vertical axis with its clock
(``Input`` messages, validated by :mod:`coadapt_study.serve.messages` before they reach this device);
:meth:`WebDevice.push_input` keeps the newest. :meth:`~HumanDevice.read` at an agent tick takes it, shaped
exactly as the local pad's (:func:`~coadapt_study.human.devices.dualshock.stick_to_force`: dead zone,
inversion, response exponent), so the human channel applies it at the next tick: the unit delay of every
device. Rumble (eq. 13 intensity) is sent as the two motor magnitudes the local pad would get
(``rumble_low_weight``/``rumble_high_weight``) for ``rumble_duration_ms``; the page plays them with
``vibrationActuator.playEffect('dual-rumble', …)``.

Latency: each read during an episode hands a :class:`TickSample` (client send time on the server clock,
server receive time, read time, the tick the input is applied at, the round-trip time) to ``on_sample``.
When the round-trip time measured by the pings exceeds ``max_rtt_ms``, the read waits (the episode and its
physics pause) with a message to the page until a ping comes back within the bound; ``on_pause`` is told
when such a pause starts and ends, so the recording marks it.

The device is opened by the session worker, which attaches the socket's sender; a browser that leaves
(:meth:`WebDevice.disconnect`) makes the next read raise :class:`DeviceError`, ending the session like an
unplugged local pad after a crash: it resumes from its last checkpoint when the link is opened again.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import HumanCommand, HumanDevice, MenuEvent
from coadapt_study.human.devices.dualshock import stick_to_force
from coadapt_study.human.devices.kind import Argument, DeviceKind
from coadapt_study.protocol.human import DeviceConfig

#: Menu moves kept while no page reads them (a held key repeats; older moves are dropped).
MENU_QUEUE = 64
#: How often a paused read re-checks the round-trip time and repeats its message, s.
PAUSE_POLL_S = 0.05


@dataclass(frozen=True, slots=True)
class TickSample:
    """The input read at one agent tick of an episode (times in ms on the server's ``time.time()`` clock).

    Attributes:
        seq: the page's sequence number of the input message (-1: none arrived yet).
        client_send_ms: when the page sent it, converted to the server clock with the current offset.
        server_recv_ms: when the server's event loop received it.
        read_ms: when the agent tick read it.
        applied_step: the agent tick (0-based step of the episode) at which the press acts.
        rtt_ms: the round-trip time of the latest ping, ms (NaN before the first).
    """

    seq: int
    client_send_ms: float
    server_recv_ms: float
    read_ms: float
    applied_step: int
    rtt_ms: float


class WebDevice(HumanDevice):
    """The pad in the participant's browser (see the module docstring).

    Args:
        cfg: the protocol's ``human.device`` section (the stick's shaping and the rumble weights).
        max_rtt_ms: largest round-trip time before an episode pauses, ms (``online.max_rtt_ms``).
    """

    def __init__(self, cfg: DeviceConfig, max_rtt_ms: float = float("inf")) -> None:
        super().__init__()
        self.cfg = cfg
        self.max_rtt_ms = float(max_rtt_ms)
        self._lock = threading.Condition()
        self._send: Callable[[dict[str, Any]], None] | None = None
        self._axis = 0.0
        self._seq = -1
        self._client_ms = self._recv_ms = float("nan")
        self._confirm = self._end_early = self._pause = False
        self._connected = True
        self._menu: deque[MenuEvent] = deque(maxlen=MENU_QUEUE)
        self._gone: str | None = None
        #: Round-trip time of the latest ping, ms, and the page clock's offset (page - server), ms.
        self.rtt_ms = float("nan")
        self.offset_ms = 0.0
        #: ``(task, episode, step)`` of the tick being read (set by the session worker), or None.
        self.tick_context: tuple[int, int, int] | None = None
        self.on_sample: Callable[[int, int, TickSample], None] | None = None
        self.on_pause: Callable[[str, dict[str, Any]], None] | None = None
        self.rumble_calls = 0

    @property
    def name(self) -> str:
        return "the participant's pad in their browser (web)"

    # -- the socket side (called from the worker's reader thread) ---------------------------------------
    def attach(self, send: Callable[[dict[str, Any]], None]) -> None:
        """The function that sends a message to the page (JSON-able dict)."""
        self._send = send

    def push_input(
        self,
        seq: int,
        axis: float,
        client_ms: float,
        recv_ms: float,
        *,
        confirm: bool = False,
        end_early: bool = False,
        pause: bool = False,
        connected: bool = True,
    ) -> None:
        """A validated ``Input`` message (times on the server clock, ms)."""
        with self._lock:
            if seq <= self._seq:
                return  # an out-of-order or repeated message: the newer one stands
            self._seq, self._axis, self._client_ms, self._recv_ms = seq, axis, client_ms, recv_ms
            self._confirm |= confirm
            self._end_early |= end_early
            self._pause |= pause
            self._connected = connected

    def push_menu(self, event: MenuEvent) -> None:
        """A validated move on a page."""
        with self._lock:
            self._menu.append(event)

    def push_clock(self, rtt_ms: float, offset_ms: float) -> None:
        """The latest ping's round-trip time and the page clock's offset estimate, ms."""
        with self._lock:
            self.rtt_ms, self.offset_ms = float(rtt_ms), float(offset_ms)
            self._lock.notify_all()

    def disconnect(self, reason: str) -> None:
        """The browser left: every later read or navigate raises DeviceError(``reason``)."""
        with self._lock:
            self._gone = reason
            self._lock.notify_all()

    def send(self, message: dict[str, Any]) -> None:
        """Send ``message`` to the page (dropped when no page is attached)."""
        if self._send is not None:
            self._send(message)

    # -- HumanDevice hooks ---------------------------------------------------------------------------
    def _open(self) -> None:
        if self._send is None:
            raise DeviceError("the web device has no browser attached; coadapt serve opens it")

    def _close(self) -> None:
        self.send({"type": "rumble", "strong": 0.0, "weak": 0.0, "duration_ms": 0})

    def _check_link(self) -> None:
        if self._gone is not None:
            raise DeviceError(f"the participant's browser left: {self._gone}")

    def _read(self) -> HumanCommand:
        context, self.tick_context = self.tick_context, None
        if context is not None:
            self._wait_for_rtt(context)
        with self._lock:
            self._check_link()
            cmd = HumanCommand(
                stick_to_force(self._axis, self.cfg.dualshock, self.cfg.force_max_n),
                confirm=self._confirm,
                end_early=self._end_early,
                pause=self._pause,
                connected=self._connected,
            )
            self._confirm = self._end_early = self._pause = False
            sample = TickSample(
                self._seq,
                self._client_ms - self.offset_ms,
                self._recv_ms,
                time.time() * 1000.0,
                (context[2] + 1) if context else -1,
                self.rtt_ms,
            )
        if context is not None and self.on_sample is not None:
            self.on_sample(context[0], context[1], sample)
        return cmd

    def _wait_for_rtt(self, context: tuple[int, int, int]) -> None:
        """Hold the tick while the round-trip time is above the bound (see the module docstring)."""
        with self._lock:
            if not self.rtt_ms > self.max_rtt_ms:
                return
            rtt = self.rtt_ms
        fields = {"task": context[0], "episode": context[1], "step": context[2], "rtt_ms": rtt}
        started = time.monotonic()
        if self.on_pause is not None:
            self.on_pause("latency_pause_started", fields)
        text = (
            f"Paused: the connection is too slow (round trip {rtt:.0f} ms, the study accepts up to "
            f"{self.max_rtt_ms:.0f} ms). The task continues when it is fast enough."
        )
        self.send({"type": "notice", "kind": "pause", "text": text})
        with self._lock:
            while self.rtt_ms > self.max_rtt_ms and self._gone is None:
                self._lock.wait(PAUSE_POLL_S)
            self._check_link()
            rtt = self.rtt_ms
        self.send({"type": "notice", "kind": "resume", "text": ""})
        if self.on_pause is not None:
            paused_s = time.monotonic() - started
            self.on_pause("latency_pause_ended", {**fields, "rtt_ms": rtt, "paused_s": round(paused_s, 3)})

    def _navigate(self) -> list[MenuEvent]:
        with self._lock:
            self._check_link()
            events = list(self._menu)
            self._menu.clear()
            self._confirm = self._end_early = self._pause = False
        return events

    def _send_feedback(self, intensity: float) -> None:
        self._check_link()
        ds = self.cfg.dualshock
        self.rumble_calls += 1
        strong, weak = intensity * ds.rumble_low_weight, intensity * ds.rumble_high_weight
        self.send(
            {
                "type": "rumble",
                "strong": strong,
                "weak": weak,
                "duration_ms": ds.rumble_duration_ms,
                "intensity": intensity,
            }
        )


#: this module's ``--device`` kind (collected by :mod:`coadapt_study.human.device_registry`)
KIND = DeviceKind(
    name="web",
    grammar="web",
    argument=Argument.NONE,
    description="the participant's own pad in their browser (Gamepad API; rumble by `playEffect`)",
    needs="`coadapt serve`, which opens it for a participant's link",
    needs_tick=False,
    factory=lambda _arg, cfg, _tick: WebDevice(cfg),
)
