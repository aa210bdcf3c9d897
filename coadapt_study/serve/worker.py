"""The session worker: one process per live participant, running :class:`~.web_session.WebSession`.

The app's event loop only relays; the worker runs the physics, the controller and PPO at wall-clock pace.
They talk over a :func:`multiprocessing.Pipe` of small tuples:

- to the worker: ``("hello", dict)``, ``("input", dict)``, ``("menu", dict)``, ``("clock", rtt_ms,
  offset_ms)``, ``("stop", reason)``: the fields of messages the app has already validated against
  :mod:`.messages`, never the browser's bytes;
- from the worker: ``("send", message)`` for the page, ``("status", dict)`` for the dashboard and
  ``("exit", summary)`` last.

A ``stop`` (the browser left or another took over) makes the device's next read raise, the session marks
itself interrupted and releases the participant's lock, and the process ends; the next connection with the
same link starts a new worker that resumes from the last completed episode.
"""

from __future__ import annotations

import multiprocessing as mp
import threading
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from coadapt_study.errors import CoadaptError, ConsentError, DeviceError
from coadapt_study.serve.messages import menu_event
from coadapt_study.study.session.pacing import REAL_TIME, Pacing


@dataclass(frozen=True, slots=True)
class WorkerSpec:
    """What a worker runs: the participant, the data folder, the protocol and its overrides."""

    participant: str
    data: Path
    protocol_path: Path | None
    overrides: tuple[str, ...]
    speed: float = 1.0  # wall-clock pacing factor (1: real time; tests may accelerate)


class _Link:
    """The worker's end of the pipe: a lock around sends, a reader thread feeding the device."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self._lock = threading.Lock()
        self.browser: dict[str, Any] = {}
        self.device: Any = None
        self.stopped: str | None = None
        self.status: dict[str, Any] = {"page": "", "task": 0, "episode": 0}
        self._pending: list[tuple] = []

    def send(self, message: dict[str, Any]) -> None:
        if message.get("type") == "page":
            self.status["page"] = message.get("page_id", "")
        elif message.get("type") == "scene":
            state = message["state"]
            self.status["task"], self.status["episode"] = state["task"], state["episode"]
        try:
            with self._lock:
                self.conn.send(("send", message))
        except (OSError, EOFError):
            self.stopped = self.stopped or "the server closed the link"

    def post(self, kind: str, body: Any) -> None:
        try:
            with self._lock:
                self.conn.send((kind, body))
        except (OSError, EOFError):
            pass

    def read_forever(self) -> None:
        while True:
            try:
                msg = self.conn.recv()
            except (EOFError, OSError):
                self._stop("the server closed the link")
                return
            self.dispatch(msg)
            if msg[0] == "stop":
                return

    def dispatch(self, msg: tuple) -> None:
        kind = msg[0]
        if kind == "hello":
            self.browser.update(msg[1])
            return
        if kind == "stop":
            self._stop(msg[1])
            return
        if self.device is None:
            self._pending.append(msg)
            return
        if kind == "input":
            f = msg[1]
            self.device.push_input(
                f["seq"],
                f["axis"],
                f["t_client_ms"],
                f["recv_ms"],
                confirm=f["confirm"],
                end_early=f["end_early"],
                pause=f["pause"],
                connected=f["connected"],
            )
        elif kind == "menu":
            self.device.push_menu(menu_event(msg[1]))
        elif kind == "clock":
            self.device.push_clock(msg[1], msg[2])

    def bind(self, device: Any) -> None:
        self.device = device
        for msg in self._pending:
            self.dispatch(msg)
        self._pending.clear()
        if self.stopped is not None:
            device.disconnect(self.stopped)

    def _stop(self, reason: str) -> None:
        self.stopped = reason
        if self.device is not None:
            self.device.disconnect(reason)


def run_worker(conn: Connection, spec: WorkerSpec, browser: dict[str, Any]) -> None:
    """The worker process's body (see the module docstring)."""
    # imports torch and MuJoCo: the app's process never does
    from coadapt_study.recording.recorder import participant_folder
    from coadapt_study.recording.records import MANIFEST_FILE
    from coadapt_study.serve.web_session import WebSession
    from coadapt_study.study.session.run import SessionOptions
    from coadapt_study.study.terminal import Terminal

    link = _Link(conn)
    link.browser.update(browser)
    reader = threading.Thread(target=link.read_forever, daemon=True, name="serve-link")
    reader.start()
    pacing = REAL_TIME if spec.speed == 1.0 else Pacing.accelerated(spec.speed)
    opts = SessionOptions(
        participant=spec.participant,
        protocol_path=spec.protocol_path,
        overrides=spec.overrides,
        device="web",
        data=spec.data,
        pacing=pacing,
        resume=(participant_folder(spec.data, spec.participant) / MANIFEST_FILE).exists(),
    )
    summary: dict[str, Any] = {"participant": spec.participant}
    t0 = time.monotonic()
    try:
        session = WebSession(opts, link.send, link.browser, Terminal(echo=False))
        link.bind(session.web)
        result = session.run()
        summary.update(status="done", condition=result.condition)
        if result.condition:
            text = "The study is complete. Thank you for taking part! You can close this window."
        else:
            reason = session.screening.reason if session.screening else "not included"
            text = (
                f"Thank you. This study needs a controller that vibrates in your browser ({reason}), so it "
                "ends here. Nothing about the tasks was recorded. You can close this window."
            )
        link.send({"type": "end", "text": text})
    except ConsentError:
        summary.update(status="declined")
        link.send(
            {"type": "end", "text": "You did not consent: nothing was recorded. You can close this window."}
        )
    except DeviceError as exc:
        summary.update(status="left", reason=str(exc))
    except CoadaptError as exc:
        summary.update(status="error", reason=str(exc))
        link.send({"type": "end", "text": f"This session cannot go on: {exc}"})
    summary["wall_s"] = round(time.monotonic() - t0, 3)
    link.post("exit", summary)


def start_worker(spec: WorkerSpec, browser: dict[str, Any]) -> tuple[mp.process.BaseProcess, Connection]:
    """A new worker process (spawned: no state of the event loop's process is inherited) and the app's
    end of its pipe."""
    ctx = mp.get_context("spawn")
    ours, theirs = ctx.Pipe(duplex=True)
    proc = ctx.Process(
        target=run_worker, args=(theirs, spec, browser), daemon=True, name=f"session-{spec.participant}"
    )
    proc.start()
    theirs.close()
    return proc, ours
