"""Keyboard fallback: hold up/down to ramp the press force, single keys for confirm / end early / pause.

Key state comes from ``pygame.key.get_pressed()``, which only updates while pygame has a focused window:
the keyboard device therefore shares the display's window. If no window exists when it opens (no display
module running), it opens a small one of its own. Tests inject ``key_state`` (anything indexable by pygame
key codes) and ``clock`` instead, and then no window is needed.

Force: every :meth:`read` changes the force by ``ramp_rate_n_per_s · dt`` (``dt`` from the monotonic clock
since the previous read; up adds, down subtracts, both cancel), clipped to ``0 .. force_max_n``. Button keys
give press events on the transition from released to held.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import HumanCommand, HumanDevice, full_scale_n, pygame_with_events
from coadapt_study.human.devices.kind import Argument, DeviceKind
from coadapt_study.protocol.human import KeyboardConfig

#: Size (px) and title of the window opened when no display window exists yet.
FALLBACK_WINDOW_SIZE = (360, 80)
FALLBACK_WINDOW_TITLE = "coadapt: keyboard input (hold up/down)"

_EVENT_KEYS = ("confirm", "end_early", "pause")


class KeyState(Protocol):
    """What ``pygame.key.get_pressed()`` returns: truthy for held keys, indexed by pygame key code."""

    def __getitem__(self, key: int) -> Any: ...


def key_codes(cfg: KeyboardConfig) -> dict[str, int]:
    """pygame key codes of the configured key names; :class:`DeviceError` names the field of a bad name."""
    pygame = pygame_with_events()
    codes = {}
    for field in ("up", "down", "confirm", "end_early", "pause"):
        name = getattr(cfg.keys, field)
        try:
            codes[field] = pygame.key.key_code(name)
        except ValueError as exc:
            raise DeviceError(f"device.keyboard.keys.{field}: unknown pygame key name {name!r}") from exc
    return codes


class KeyboardDevice(HumanDevice):
    """Keys as the human's force input; no vibrotactile channel (feedback values are kept, not shown).

    Args:
        cfg: ramp rate and key names.
        force_max_n: upper force limit in N.
        key_state: returns the current key state; ``pygame.key.get_pressed`` (with event pumping) if None.
        clock: monotonic time in s.
    """

    #: Keys reach pygame through the participant window (the session refuses ``--no-display``).
    needs_window = True

    def __init__(
        self,
        cfg: KeyboardConfig,
        force_max_n: float,
        *,
        key_state: Callable[[], KeyState] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        super().__init__()
        force_max_n = full_scale_n(force_max_n)
        self.cfg = cfg
        self.force_max_n = float(force_max_n)
        self._key_state = key_state
        self._clock = clock
        self._codes: dict[str, int] = {}
        self._pg: Any = None
        self._force = 0.0
        self._last_t: float | None = None
        self._prev = dict.fromkeys(_EVENT_KEYS, False)
        #: The last intensity passed to :meth:`send_feedback` (the keyboard cannot vibrate).
        self.last_feedback = 0.0

    @property
    def name(self) -> str:
        """``keyboard``."""
        return "keyboard"

    def _open(self) -> None:
        self._codes = key_codes(self.cfg)
        if self._key_state is None:
            pg = pygame_with_events()
            if pg.display.get_surface() is None:
                pg.display.set_mode(FALLBACK_WINDOW_SIZE)
                pg.display.set_caption(FALLBACK_WINDOW_TITLE)
            self._pg = pg
        self._force = 0.0
        self._last_t = None
        state = self._state()
        self._prev = {k: bool(state[self._codes[k]]) for k in _EVENT_KEYS}

    def _close(self) -> None:
        self._pg = None

    def _state(self) -> KeyState:
        if self._key_state is not None:
            return self._key_state()
        self._pg.event.pump()
        return self._pg.key.get_pressed()

    def _read(self) -> HumanCommand:
        now = self._clock()
        dt = 0.0 if self._last_t is None else max(0.0, now - self._last_t)
        self._last_t = now
        state = self._state()
        direction = int(bool(state[self._codes["up"]])) - int(bool(state[self._codes["down"]]))
        self._force = min(
            self.force_max_n, max(0.0, self._force + direction * self.cfg.ramp_rate_n_per_s * dt)
        )
        held = {k: bool(state[self._codes[k]]) for k in _EVENT_KEYS}
        events = {k: held[k] and not self._prev[k] for k in _EVENT_KEYS}
        self._prev = held
        return HumanCommand(force_n=self._force, **events)

    def _send_feedback(self, intensity: float) -> None:
        self.last_feedback = intensity


#: this module's ``--device`` kind (collected by :mod:`coadapt_study.human.device_registry`)
KIND = DeviceKind(
    name="keyboard",
    grammar="keyboard",
    argument=Argument.NONE,
    description="the keyboard: hold up/down to ramp the press force; keys for confirm, end early, pause",
    needs="the participant window (keys arrive through it); no rumble",
    needs_tick=False,
    factory=lambda _arg, cfg, _tick: KeyboardDevice(cfg.keyboard, cfg.force_max_n),
)
