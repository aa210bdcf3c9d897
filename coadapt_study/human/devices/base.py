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

What a device can do beyond reading and rumbling is declared on the class, with a default here, so that
the session and :class:`~coadapt_study.human.channel.HumanChannel` ask the device instead of guessing from
its spec string:

- :attr:`~HumanDevice.paced` (default True): a person holds it: wall-clock pacing, the window on by
  default, ✕ to start each episode, the pages answered by hand;
- :attr:`~HumanDevice.needs_window` (False): its input arrives through the participant window (keys);
- :attr:`~HumanDevice.answers_questionnaires` (False): it gives consent and answers the questionnaires
  itself (:meth:`~HumanDevice.answer`);
- :attr:`~HumanDevice.snapshots` (False): its state is saved with each checkpoint and restored on resume
  (:meth:`~HumanDevice.snapshot`, :func:`restore_device`); the recorder saves it as JSON and arrays
  that cannot run code, holding only the classes the device registered (:func:`snapshot_classes`);
- :meth:`~HumanDevice.observe`, :meth:`~HumanDevice.new_episode`, :meth:`~HumanDevice.begin_task`
  (no-ops): it sees each tick's display percept, is told an episode or a task block starts.
"""

from __future__ import annotations

import copy
import math
import os
from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import StrEnum
from types import ModuleType, TracebackType
from typing import Any, ClassVar, Self

from coadapt_study.errors import DeviceError
from coadapt_study.human.percept import DisplayPercept
from coadapt_study.protocol.study import Questionnaire


def pygame_with_events() -> ModuleType:
    """Import pygame with its event system and joystick module started (imported lazily, no banner).

    pygame's event queue needs the video subsystem, so this runs ``pygame.display.init()`` (no window is
    opened). Headless machines need ``SDL_VIDEODRIVER=dummy``. The pad keeps reporting while the window is
    not focused (``SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS=1``; SDL's default drops pad input then), so an
    experimenter typing in the terminal does not freeze the participant's input.
    """
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
    # here, not at the top: pygame reads these variables at import; only devices and windows need it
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


def full_scale_n(force_max_n: float) -> float:
    """A device's full-scale press force in N, checked (> 0; NaN is refused too)."""
    if not force_max_n > 0.0:
        raise DeviceError(f"force_max_n must be > 0 N, got {force_max_n}")
    return float(force_max_n)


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
    """An input device of the human agent (PS4 pad, keyboard, script, synthetic participant).

    The class attributes and the hook methods below are its capabilities (listed in the module docstring);
    a subclass overrides only what it can do.
    """

    #: A person holds the device: the session keeps wall-clock pacing, opens the window by default, waits
    #: for ✕ before each episode and lets the person answer the pages. The default is True because a new
    #: input device is a person's unless it says otherwise; scripts and the synthetic participant say so.
    paced: ClassVar[bool] = True
    #: Its input arrives through the participant window (the keyboard's keys), so it needs the window.
    needs_window: ClassVar[bool] = False
    #: It gives consent and answers the questionnaires itself (:meth:`answer`); else a person or an
    #: answers file does.
    answers_questionnaires: ClassVar[bool] = False
    #: Its state is saved beside every checkpoint (:meth:`snapshot`) and restored on resume
    #: (:func:`restore_device`): a device that learns across episodes (the synthetic participant).
    snapshots: ClassVar[bool] = False

    def __init__(self) -> None:
        self._is_open = False

    def __getstate__(self) -> dict[str, Any]:
        """A saved device comes back closed: open handles (a pad, a window) do not survive saving, so
        the restored device is opened again with :meth:`open` (a resumed synthetic session does so)."""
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

    # -- capabilities (defaults; see the module docstring) ----------------------------------------------
    def observe(self, percept: DisplayPercept) -> None:
        """See what the display shows at this agent tick (the channel calls it every tick)."""
        return  # default: a device that does not look

    def new_episode(self) -> None:
        """An episode starts (the channel's reset calls it)."""
        return  # default: a device without per-episode state

    def begin_task(self, task: int) -> None:
        """Task block ``task`` starts (1-based; called once per block)."""
        return  # default: a device without per-task state

    def answer(self, questionnaire: Questionnaire) -> dict[str, Any]:
        """The device's own answers to ``questionnaire`` (item id -> value), when
        :attr:`answers_questionnaires`; otherwise DeviceError."""
        raise DeviceError(f"{self.name} does not answer questionnaires ({questionnaire.id}); a person does")

    def snapshot(self) -> HumanDevice:
        """A closed copy of the device as it is now (see :meth:`__getstate__`), when :attr:`snapshots`;
        otherwise DeviceError. It holds objects of :func:`snapshot_classes` only, which is what lets the
        recorder save it without pickle (``recording/state_codec.py``)."""
        if not self.snapshots:
            raise DeviceError(f"{self.name} keeps no state to save with a checkpoint")
        return copy.deepcopy(self)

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


#: The classes a device snapshot may hold (:func:`register_snapshot_classes`).
_SNAPSHOT_CLASSES: list[type] = []


def register_snapshot_classes(*classes: type) -> None:
    """Allow ``classes`` (a snapshotting device and the parts of its state) in device snapshots; a saved
    snapshot naming any other class is refused when read back, and nothing of it is built."""
    _SNAPSHOT_CLASSES.extend(c for c in classes if c not in _SNAPSHOT_CLASSES)


def snapshot_classes() -> tuple[type, ...]:
    """The classes registered with :func:`register_snapshot_classes`."""
    return tuple(_SNAPSHOT_CLASSES)


def restore_device(device: object) -> HumanDevice:
    """The device of a :meth:`HumanDevice.snapshot` read back (closed; open it again); DeviceError if
    ``device`` is something else."""
    if not isinstance(device, HumanDevice):
        raise DeviceError(f"a device snapshot holds a {type(device).__name__}, not a HumanDevice")
    return device
