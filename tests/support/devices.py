"""A human device that replays a fixed list of commands, for tests of what drives a device."""

from __future__ import annotations

from typing import Any

from coadapt_study.human.channel import DisplayPercept
from coadapt_study.human.devices.base import HumanCommand, HumanDevice


class ListDevice(HumanDevice):
    """Replays a list of commands (the last one repeats); records every call it receives."""

    def __init__(self, commands: list[HumanCommand]) -> None:
        super().__init__()
        self.commands = commands
        self.i = 0
        self.calls: list[tuple[str, Any]] = []

    @property
    def name(self) -> str:
        return "list"

    def _open(self) -> None: ...

    def _close(self) -> None: ...

    def _read(self) -> HumanCommand:
        self.calls.append(("read", None))
        cmd = self.commands[min(self.i, len(self.commands) - 1)]
        self.i += 1
        return cmd

    def _send_feedback(self, intensity: float) -> None:
        self.calls.append(("send_feedback", intensity))

    def observe(self, percept: DisplayPercept) -> None:
        self.calls.append(("observe", percept))

    def new_episode(self) -> None:
        self.calls.append(("new_episode", None))
