"""What every human input device provides: a :class:`HumanCommand` per agent tick and a rumble channel.

A device is a context manager::

    with open_device("ps4", cfg) as device:
        cmd = device.read()                # once per agent tick
        device.send_feedback(intensity)    # eq. 13 intensity in [0, 1], once per agent tick

Subclasses implement the protected hooks ``_open``, ``_close``, ``_read`` and ``_send_feedback``; the public
methods check the device state and the values crossing the boundary.

Outside the task (consent, questionnaires, breaks) the participant moves through pages:
:meth:`HumanDevice.navigate` returns the menu moves made on the device since the last call
(:class:`MenuEvent`). A device without a menu input (keyboard: its keys reach the page through the
window; scripts) returns none by default.
"""

from __future__ import annotations

import math
import os
from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import StrEnum
from types import ModuleType, TracebackType
from typing import Any, Self

from coadapt_study.errors import DeviceError


def pygame_with_events() -> ModuleType:
    """Import pygame with its event system and joystick module started (imported lazily, no banner).

    pygame's event queue needs the video subsystem, so this runs ``pygame.display.init()`` (no window is
    opened). Headless machines need ``SDL_VIDEODRIVER=dummy``. The pad keeps reporting while the window is
    not focused (``SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS=1``; SDL's default drops pad input then), so an
    experimenter typing in the terminal does not freeze the participant's input.
    """
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
    import pygame

    try:
        if not pygame.display.get_init():
            pygame.display.init()
        if not pygame.joystick.get_init():
            pygame.joystick.init()
    except pygame.error as exc:
        raise DeviceError(
            f"pygame cannot start its event system ({exc}); "
            "on a machine without a display set SDL_VIDEODRIVER=dummy"
        ) from exc
    return pygame


@dataclass(frozen=True, slots=True)
class HumanCommand:
    """The human's input at one agent tick.

    Attributes:
        force_n: press force in N along -z, ``0 .. force_max_n`` of the device (the paper: 0-100 N).
        confirm: the confirm button was pressed since the last read (an event, not a held state).
        end_early: the end-early button was pressed since the last read.
        pause: the pause button was pressed since the last read, or the device was just unplugged.
        connected: the device is present; while False, ``force_n`` ramps to zero.
    """

    force_n: float
    confirm: bool = False
    end_early: bool = False
    pause: bool = False
    connected: bool = True

    def __post_init__(self) -> None:
        if not math.isfinite(self.force_n) or self.force_n < 0.0:
            raise DeviceError(f"HumanCommand.force_n must be a finite press force >= 0 N, got {self.force_n}")


class MenuAction(StrEnum):
    """A move on a participant page: the pad's d-pad / stick, ✕ and ○, or their keyboard and mouse keys."""

    UP = "up"
    DOWN = "down"
    LEFT = "left"
    RIGHT = "right"
    CONFIRM = "confirm"  # ✕ (cross), Enter, a click on the focused control
    BACK = "back"  # ○ (circle), Escape
    TEXT = "text"  # typed characters (``MenuEvent.text``), keyboard only
    ERASE = "erase"  # Backspace in a text field
    CLICK = "click"  # a mouse click at ``MenuEvent.pos`` (window px)
    SCROLL = "scroll"  # a mouse wheel step (``MenuEvent.amount``: + up, - down)


@dataclass(frozen=True, slots=True)
class MenuEvent:
    """One input on a participant page.

    Attributes:
        action: what was done.
        text: the typed characters (``TEXT`` only).
        pos: the click position in window px (``CLICK`` only).
        amount: wheel steps, + = up (``SCROLL`` only).
    """

    action: MenuAction
    text: str = ""
    pos: tuple[int, int] | None = None
    amount: int = 0


class HumanDevice(ABC):
    """An input device of the human agent (PS4 pad, keyboard, script, synthetic participant)."""

    def __init__(self) -> None:
        self._is_open = False

    def __getstate__(self) -> dict[str, Any]:
        """A pickled device comes back closed: open handles (a pad, a window) do not survive pickling,
        so the restored device is opened again with :meth:`open` (a resumed synthetic session does so)."""
        state = self.__dict__.copy()
        state["_is_open"] = False
        return state

    @property
    @abstractmethod
    def name(self) -> str:
        """A short human-readable name, e.g. ``"PS4 pad 'Wireless Controller' (#0)"``."""

    @property
    def is_open(self) -> bool:
        """True between :meth:`open` and :meth:`close`."""
        return self._is_open

    def open(self) -> Self:
        """Acquire the device. Raises :class:`DeviceError` when it is missing or unusable."""
        if not self._is_open:
            self._open()
            self._is_open = True
        return self

    def close(self) -> None:
        """Release the device (stops any rumble). Safe to call twice."""
        if self._is_open:
            self._is_open = False
            self._close()

    def read(self) -> HumanCommand:
        """The command for this agent tick; button events are those since the previous read."""
        self._require_open("read")
        return self._read()

    def navigate(self) -> list[MenuEvent]:
        """Menu moves made on the device since the last call (pages between the tasks), oldest first.

        Calling it also consumes the device's pending button presses, so a ✕ that confirmed a page does not
        start the next episode. The default gives none (see the module docstring).
        """
        self._require_open("navigate")
        return self._navigate()

    def _navigate(self) -> list[MenuEvent]:
        return []

    def send_feedback(self, intensity: float) -> None:
        """Set the vibrotactile intensity in [0, 1] (eq. 13); call once per agent tick."""
        self._require_open("send_feedback")
        value = float(intensity)
        if not (0.0 <= value <= 1.0):  # also rejects NaN
            raise DeviceError(f"feedback intensity must be in [0, 1], got {intensity}")
        self._send_feedback(value)

    def __enter__(self) -> Self:
        return self.open()

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def _require_open(self, what: str) -> None:
        if not self._is_open:
            raise DeviceError(f"{what}() on {self.name}, which is not open; use open() or a with-block")

    @abstractmethod
    def _open(self) -> None: ...

    @abstractmethod
    def _close(self) -> None: ...

    @abstractmethod
    def _read(self) -> HumanCommand: ...

    @abstractmethod
    def _send_feedback(self, intensity: float) -> None: ...
