"""The session of ``coadapt run``, in the participant's browser.

:class:`WebSession` is :class:`~coadapt_study.study.session.run.Session` (the same consent, questionnaires,
training, task blocks, checkpoints and recording) with the browser in the places of the window and the
pad: the :class:`~coadapt_study.human.devices.web.WebDevice` (``--device web``), a
:class:`~coadapt_study.serve.display.WebDisplay` and the :class:`~coadapt_study.serve.pages.WebPageFlow`.
It overrides only the session's hooks for the window and adds the pad check before the condition is
assigned, the web fields of the manifest and the per-tick latency record.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from coadapt_study.errors import OnlineError
from coadapt_study.human.channel import HumanChannel
from coadapt_study.human.devices import HumanDevice
from coadapt_study.human.devices.web import WebDevice
from coadapt_study.protocol.study import ConditionConfig, TaskBlock
from coadapt_study.recording.atomic import append_line
from coadapt_study.recording.recorder import ParticipantRecorder, utc_now_iso
from coadapt_study.serve.display import WebDisplay
from coadapt_study.serve.latency import LatencyLog, latency_summary
from coadapt_study.serve.pages import Screening, WebPageFlow
from coadapt_study.serve.tokens import ONLINE_DIR
from coadapt_study.study.block import BlockOutcome, BlockRunner
from coadapt_study.study.screens import TaskScreens
from coadapt_study.study.session.run import Session, SessionOptions
from coadapt_study.study.terminal import Terminal

#: The screening log of the data folder: every pad check, passed or not (``DATA/_online/``).
SCREENING_FILE = "screening.jsonl"
#: What the manifest's ``transport`` says for a session in the browser.
TRANSPORT = "web"


def screening_rows(data: Path) -> list[dict[str, Any]]:
    """Every recorded pad check of the data folder, oldest first."""
    path = Path(data) / ONLINE_DIR / SCREENING_FILE
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


class WebSession(Session):
    """:class:`~coadapt_study.study.session.run.Session` in the browser (see the module docstring).

    Args:
        opts: the session's options (``device`` is ``web``; ``resume`` is on: a returning participant
            continues).
        send: sends one JSON-able message to the page.
        browser: what the page said in its ``hello`` (user agent, pad id, rumble capability); the worker
            keeps it current as the page re-sends it.
    """

    page_flow_class = WebPageFlow

    def __init__(
        self,
        opts: SessionOptions,
        send: Callable[[dict[str, Any]], None],
        browser: dict[str, Any],
        terminal: Terminal | None = None,
    ) -> None:
        super().__init__(opts, terminal)
        if not isinstance(self.device, WebDevice):
            raise OnlineError(f"a web session needs --device web, not {opts.device!r}")
        self.web: WebDevice = self.device
        self.web.max_rtt_ms = float(self.protocol.online.max_rtt_ms)
        self.web.attach(send)
        self.send = send
        self.browser = browser
        self.screening: Screening | None = None
        self.latency = LatencyLog(session=0)
        self._rec: ParticipantRecorder | None = None
        self.web.on_sample = self.latency.add
        self.web.on_pause = self._paused
        self._check_not_screened_out()

    # -- window hooks ----------------------------------------------------------------------------------
    def _make_display(self, stack: ExitStack) -> Any:
        if self._display is None:
            self._display = WebDisplay(self.loop.plant.model, self.loop.plant.marker_mocap, self.send)
        return self._display

    def _wait_to_start(self, channel: HumanChannel, screens: TaskScreens) -> Callable[[int, int], None]:
        """Before each episode: the start screen with the live input until ✕ (pad), Enter or a click."""

        def wait(task: int, episode: int) -> None:
            self.latency.flush()
            force, plant, display = 0.0, self.loop.plant, self._make_display(ExitStack())
            while True:
                plant.update_marker()
                display.draw(plant.data, screens.start(force, episode))
                cmd = self.web.read()
                force = cmd.force_n
                if cmd.confirm:
                    return
                self.opts.pacing.sleep(self.tick_s)

        return wait

    def _tick_hook(self, runner: BlockRunner, block: TaskBlock, display: Any) -> Callable[[Any], None] | None:
        """Per agent tick: tell the device which tick its next read serves (the latency record)."""
        inner = super()._tick_hook(runner, block, display)

        def on_tick(info: Any) -> None:
            self.web.tick_context = (block.task, runner.current_episode, int(info["step"]))
            if inner is not None:
                inner(info)

        return on_tick

    def _block(
        self,
        rec: ParticipantRecorder,
        device: HumanDevice,
        condition: ConditionConfig,
        block: TaskBlock,
        display: Any,
    ) -> BlockOutcome:
        self._rec = rec
        self.latency.session, self.latency.folder = rec.session, rec.folder
        try:
            return super()._block(rec, device, condition, block, display)
        finally:
            self.latency.flush()
            if self._flow is not None:
                self._flow.resend()

    def _learning_hook(
        self, display: Any, runner: BlockRunner, screens: TaskScreens
    ) -> Callable[[float], None]:
        """The PPO update's progress, about five times a second (the update's callback is much faster)."""
        last = [-1.0]

        def progress(p: float) -> None:
            if p - last[0] >= 0.05 or p >= 1.0:
                last[0] = p
                display.draw(self.loop.plant.data, screens.learning(p, runner.current_episode))

        return progress

    # -- the pad check ---------------------------------------------------------------------------------
    def _check_not_screened_out(self) -> None:
        if any(r["participant"] == self.pid and not r["passed"] for r in screening_rows(self.data)):
            raise OnlineError(f"{self.pid} did not pass the controller check; the link is closed")

    def _screening_passed(self, device: HumanDevice) -> bool:
        flow = self._page_flow(device)
        needs = any(c.vibrotactile for c in self.study.conditions)
        result = flow.pad_check(
            needs, lambda: (self.browser.get("pad_id", ""), bool(self.browser.get("rumble")))
        )
        self.screening = result
        row = {
            "participant": self.pid,
            "passed": result.passed,
            "reason": result.reason,
            "pad_id": result.pad_id,
            "rumble_capable": result.rumble_capable,
            "felt": result.felt,
            "needs_rumble": result.needs_rumble,
            "user_agent": self.browser.get("user_agent", ""),
            "at": utc_now_iso(),
        }
        path = self.data / ONLINE_DIR / SCREENING_FILE
        path.parent.mkdir(parents=True, exist_ok=True)
        append_line(path, json.dumps(row, sort_keys=True))
        return result.passed

    def _paused(self, name: str, fields: dict[str, Any]) -> None:
        if self._rec is not None:
            self._rec.event(name, **fields)

    # -- manifest --------------------------------------------------------------------------------------
    def _manifest(self, condition: ConditionConfig) -> dict[str, Any]:
        screening = self.screening
        return {
            **super()._manifest(condition),
            "transport": TRANSPORT,
            "user_agent": self.browser.get("user_agent", ""),
            "pad_id": screening.pad_id if screening else self.browser.get("pad_id", ""),
            "rumble_capable": screening.rumble_capable if screening else bool(self.browser.get("rumble")),
            "rumble_felt": screening.felt if screening else None,
            "max_rtt_ms": self.protocol.online.max_rtt_ms,
        }

    def _manifest_at_end(self, rec: ParticipantRecorder) -> dict[str, Any]:
        return {"latency": latency_summary(rec.folder, self.tick_s)}
