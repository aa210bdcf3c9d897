"""The PS4 DualShock 4 through pygame's SDL joystick API: right stick → press force, rumble ← eq. 13.

Stick to force (``DualShockConfig``): the configured axis value ``v`` in [-1, 1] (SDL: forward is negative)
becomes ``u = -v`` when ``invert`` (stick forward = press harder), is clipped to [0, 1] (pulling back = no
press), passes the dead zone ``u' = (u - dz) / (1 - dz)`` (0 inside it, so full deflection is still full
scale), and gives ``force_n = force_max_n · u'**response_exponent``.

Buttons give *press events*: true in the first :meth:`read` after the button went down (SDL's button-down
events and the polled state are both used, so a tap shorter than a tick still counts, and another part of
the program draining pygame's queue cannot swallow a press).

Hot-plug: removal is noticed from ``JOYDEVICEREMOVED`` or from a change of the device count. Then
``read()`` returns ``connected=False``, a ``pause`` event once, and a force that ramps linearly from its last
value to zero over ``unplug_ramp_s`` (the clock is injectable). A matching pad that appears again
(``JOYDEVICEADDED``) is re-acquired and reading continues with ``connected=True``.

Only joystick and game-controller events are taken from pygame's queue; other events (keys, window) are
left for the display.

Which raw indices the configured inputs are, and which joystick is the pad: :mod:`.sdl_mapping`.

Pages (:meth:`navigate`): the d-pad (SDL buttons ``dpup`` .. ``dpright`` or hat 0, whichever the pad's
mapping uses) and the left stick (past :data:`MENU_STICK_THRESHOLD`, repeating while held) move, ✕
confirms and ○ (``buttons.back``) goes back.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import (
    HumanCommand,
    HumanDevice,
    MenuAction,
    MenuEvent,
    full_scale_n,
    pygame_with_events,
)
from coadapt_study.human.devices.kind import Argument, DeviceKind
from coadapt_study.human.devices.sdl_mapping import (
    MenuLayout,
    PadLayout,
    controller_mapping,
    pad_matches,
    resolve_layout,
    resolve_menu_layout,
)
from coadapt_study.protocol.human import DualShockConfig

_AXIS_SCALE = 32768.0
#: Stick deflection (fraction of full scale) that counts as a menu move on a page.
MENU_STICK_THRESHOLD = 0.5
#: A stick held past the threshold repeats its move after this delay, then at this period, s.
MENU_REPEAT_DELAY_S = 0.45
MENU_REPEAT_PERIOD_S = 0.15


def stick_to_force(value: float, cfg: DualShockConfig, force_max_n: float) -> float:
    """Press force in N for a stick value in [-1, 1] (SDL sign), per the module docstring."""
    u = -value if cfg.invert else value
    u = min(1.0, max(0.0, u))
    if u <= cfg.dead_zone:
        return 0.0
    u = (u - cfg.dead_zone) / (1.0 - cfg.dead_zone)
    return force_max_n * u**cfg.response_exponent


class DualShockDevice(HumanDevice):
    """A PS4 pad (or any pad ``cfg`` selects) as the human's force input and rumble output.

    Args:
        cfg: pad selection, axis shaping, buttons, rumble and unplug behaviour.
        force_max_n: full-scale press force in N (stick fully forward).
        clock: monotonic time in s, for the unplug ramp (injectable for tests).
    """

    def __init__(
        self, cfg: DualShockConfig, force_max_n: float, *, clock: Callable[[], float] = time.monotonic
    ) -> None:
        super().__init__()
        force_max_n = full_scale_n(force_max_n)
        self.cfg = cfg
        self.force_max_n = float(force_max_n)
        self._clock = clock
        self._pg: Any = None
        self._joy: Any = None
        self._instance_id: int | None = None
        self._layout: PadLayout | None = None
        self._pad_name = "PS4 pad"
        self._connected = False
        self._last_count = 0
        self._prev = {"confirm": False, "end_early": False, "pause": False}
        self._last_force = 0.0
        self._ramp_from = 0.0
        self._removed_at = 0.0
        self._pause_pending = False
        self._event_types: list[int] = []
        self._menu: MenuLayout | None = None
        self._menu_prev: dict[int, bool] = {}
        self._stick_dir: MenuAction | None = None
        self._stick_next = 0.0

    @property
    def name(self) -> str:
        """E.g. ``PS4 pad 'Wireless Controller' (#0)``."""
        return self._pad_name

    @property
    def connected(self) -> bool:
        """True while the pad is present."""
        return self._connected

    @property
    def layout(self) -> PadLayout | None:
        """Raw joystick indices in use (after SDL mapping resolution), None before open."""
        return self._layout

    def stick_value(self) -> float:
        """Press-axis value in [-1, 1], SDL sign (forward negative), as of the last read; 0 if unplugged."""
        if not self._connected or self._joy is None or self._layout is None:
            return 0.0
        return min(1.0, max(-1.0, self._layout.axis_sign * self._joy.get_axis(self._layout.axis)))

    @property
    def event_types(self) -> list[int]:
        """The pygame event types this device takes from the queue (others are left for the window)."""
        return list(self._event_types)

    def held_buttons(self) -> dict[str, bool]:
        """Which controls are held now: ``confirm``, ``back``, ``end_early``, ``pause`` and the d-pad ``up`` /
        ``down`` / ``left`` / ``right`` (buttons or hat 0), as of the last read; all False while unplugged."""
        names = ("confirm", "back", "end_early", "pause", "up", "down", "left", "right")
        held = dict.fromkeys(names, False)
        joy, lay, menu = self._joy, self._layout, self._menu
        if not self._connected or joy is None or lay is None or menu is None:
            return held
        n = joy.get_numbuttons()
        for name, raw in (
            ("confirm", lay.confirm),
            ("end_early", lay.end_early),
            ("pause", lay.pause),
            ("back", menu.back),
        ):
            held[name] = raw is not None and raw < n and bool(joy.get_button(raw))
        for raw, action in menu.dpad:
            held[action.value] = held[action.value] or (raw < n and bool(joy.get_button(raw)))
        if joy.get_numhats():
            x, y = joy.get_hat(0)
            held["up"] |= y > 0
            held["down"] |= y < 0
            held["left"] |= x < 0
            held["right"] |= x > 0
        return held

    # -- HumanDevice hooks ------------------------------------------------------------------------------
    def _open(self) -> None:
        pg = pygame_with_events()
        self._pg = pg
        self._event_types = [
            pg.JOYAXISMOTION,
            pg.JOYBALLMOTION,
            pg.JOYHATMOTION,
            pg.JOYBUTTONDOWN,
            pg.JOYBUTTONUP,
            pg.JOYDEVICEADDED,
            pg.JOYDEVICEREMOVED,
            pg.CONTROLLERAXISMOTION,
            pg.CONTROLLERBUTTONDOWN,
            pg.CONTROLLERBUTTONUP,
            pg.CONTROLLERDEVICEADDED,
            pg.CONTROLLERDEVICEREMOVED,
            pg.CONTROLLERDEVICEREMAPPED,
            pg.CONTROLLERTOUCHPADDOWN,
            pg.CONTROLLERTOUCHPADMOTION,
            pg.CONTROLLERTOUCHPADUP,
            pg.CONTROLLERSENSORUPDATE,
        ]
        pg.event.pump()
        index = self._find_index()
        if index is None:
            seen = [pg.joystick.Joystick(i).get_name() for i in range(pg.joystick.get_count())]
            if self.cfg.index is not None:
                raise DeviceError(
                    f"no pad at device.dualshock.index={self.cfg.index}; SDL sees {len(seen)}: {seen}"
                )
            raise DeviceError(
                f"no PS4 pad found (vendor 0x{self.cfg.vendor_id:04x} or name /{self.cfg.name_pattern}/); "
                f"SDL sees {len(seen)} joystick(s): {seen}"
            )
        self._acquire(index)

    def _close(self) -> None:
        if self._joy is not None and self._connected:
            self._joy.stop_rumble()
        self._joy = None
        self._connected = False

    def _read(self) -> HumanCommand:
        pressed_raw, _ = self._poll()
        if not self._connected:
            return self._disconnected_command()
        return self._connected_command(pressed_raw)

    def _navigate(self) -> list[MenuEvent]:
        pressed_raw, hats = self._poll()
        if not self._connected or self._joy is None or self._menu is None:
            return []
        menu, joy = self._menu, self._joy
        out: list[MenuEvent] = []
        buttons = [(menu.confirm, MenuAction.CONFIRM), *menu.dpad]
        if menu.back is not None and menu.back < joy.get_numbuttons():
            buttons.append((menu.back, MenuAction.BACK))
        for raw, action in buttons:
            held = bool(joy.get_button(raw))
            if (held and not self._menu_prev.get(raw, False)) or raw in pressed_raw:
                out.append(MenuEvent(action))
            self._menu_prev[raw] = held
        for x, y in hats:
            for hit, action in (
                (y > 0, MenuAction.UP),
                (y < 0, MenuAction.DOWN),
                (x < 0, MenuAction.LEFT),
                (x > 0, MenuAction.RIGHT),
            ):
                if hit:
                    out.append(MenuEvent(action))
        out.extend(self._stick_moves(joy, menu))
        self._prev = self._button_state()  # a ✕ used on a page is no episode start
        return out

    def _stick_moves(self, joy: Any, menu: MenuLayout) -> list[MenuEvent]:
        """The left stick as a menu move: once when pushed past the threshold, then repeating while held."""
        n = joy.get_numaxes()
        x = joy.get_axis(menu.stick_x) if menu.stick_x < n else 0.0
        y = joy.get_axis(menu.stick_y) if menu.stick_y < n else 0.0
        direction: MenuAction | None = None
        if abs(y) >= MENU_STICK_THRESHOLD and abs(y) >= abs(x):
            direction = MenuAction.UP if y < 0 else MenuAction.DOWN
        elif abs(x) >= MENU_STICK_THRESHOLD:
            direction = MenuAction.LEFT if x < 0 else MenuAction.RIGHT
        now = self._clock()
        if direction != self._stick_dir:
            self._stick_dir = direction
            self._stick_next = now + MENU_REPEAT_DELAY_S
            return [MenuEvent(direction)] if direction is not None else []
        if direction is not None and now >= self._stick_next:
            self._stick_next = now + MENU_REPEAT_PERIOD_S
            return [MenuEvent(direction)]
        return []

    def _poll(self) -> tuple[set[int], list[tuple[int, int]]]:
        """Drain the pad's events, follow unplug / re-plug; button-down indices and hat values since last."""
        pg = self._pg
        removed = added = False
        pressed_raw: set[int] = set()
        hats: list[tuple[int, int]] = []
        for event in pg.event.get(eventtype=self._event_types):
            if (
                event.type == pg.JOYDEVICEREMOVED
                and self._connected
                and event.instance_id == self._instance_id
            ):
                removed = True
            elif event.type == pg.JOYDEVICEADDED:
                added = True
            elif (
                event.type == pg.JOYBUTTONDOWN and self._connected and event.instance_id == self._instance_id
            ):
                pressed_raw.add(event.button)
            elif event.type == pg.JOYHATMOTION and self._connected and event.instance_id == self._instance_id:
                hats.append((int(event.value[0]), int(event.value[1])))
        count = pg.joystick.get_count()
        if self._connected:
            if removed or (count != self._last_count and not self._still_present()):
                self._on_removed()
        elif added or count != self._last_count:
            index = self._find_index()
            if index is not None:
                self._acquire(index)
                pressed_raw.clear()  # buttons held while plugging in are not presses
                hats.clear()
        self._last_count = pg.joystick.get_count()
        return pressed_raw, hats

    def _send_feedback(self, intensity: float) -> None:
        if not self._connected or self._joy is None:
            return
        self._joy.rumble(
            intensity * self.cfg.rumble_low_weight,
            intensity * self.cfg.rumble_high_weight,
            self.cfg.rumble_duration_ms,
        )

    # -- internals --------------------------------------------------------------------------------------
    def _find_index(self) -> int | None:
        pg = self._pg
        count = pg.joystick.get_count()
        if self.cfg.index is not None:
            return self.cfg.index if self.cfg.index < count else None
        for i in range(count):
            joy = pg.joystick.Joystick(i)
            if pad_matches(joy.get_name(), joy.get_guid(), self.cfg):
                return i
        return None

    def _acquire(self, index: int) -> None:
        pg = self._pg
        joy = pg.joystick.Joystick(index)
        if not joy.get_init():
            joy.init()
        self._joy = joy
        self._instance_id = joy.get_instance_id()
        mapping = controller_mapping(index)
        self._layout = resolve_layout(self.cfg, mapping)
        self._check_layout(joy)
        self._menu = resolve_menu_layout(self.cfg, mapping, self._layout.confirm)
        self._pad_name = f"PS4 pad {joy.get_name()!r} (#{index})"
        pg.event.get(eventtype=self._event_types)  # stale events from before the acquisition
        self._prev = self._button_state()
        self._menu_prev = {i: bool(joy.get_button(i)) for i in range(joy.get_numbuttons())}
        self._stick_dir = None
        self._connected = True
        self._last_count = pg.joystick.get_count()

    def _check_layout(self, joy: Any) -> None:
        assert self._layout is not None
        lay = self._layout
        if lay.axis >= joy.get_numaxes():
            raise DeviceError(
                f"pad {joy.get_name()!r} has {joy.get_numaxes()} axes, axis {lay.axis} configured"
            )
        for what in ("confirm", "end_early", "pause"):
            if getattr(lay, what) >= joy.get_numbuttons():
                raise DeviceError(
                    f"pad {joy.get_name()!r} has {joy.get_numbuttons()} buttons, "
                    f"{what} = {getattr(lay, what)} configured"
                )

    def _still_present(self) -> bool:
        pg = self._pg
        return any(
            pg.joystick.Joystick(i).get_instance_id() == self._instance_id
            for i in range(pg.joystick.get_count())
        )

    def _button_state(self) -> dict[str, bool]:
        lay = self._layout
        assert lay is not None and self._joy is not None
        return {w: bool(self._joy.get_button(getattr(lay, w))) for w in ("confirm", "end_early", "pause")}

    def _on_removed(self) -> None:
        self._connected = False
        self._joy = None
        self._ramp_from = self._last_force
        self._removed_at = self._clock()
        self._pause_pending = True

    def _disconnected_command(self) -> HumanCommand:
        ramp = self.cfg.unplug_ramp_s
        elapsed = self._clock() - self._removed_at
        fraction = max(0.0, 1.0 - elapsed / ramp) if ramp > 0.0 else 0.0
        self._last_force = self._ramp_from * fraction
        pause, self._pause_pending = self._pause_pending, False
        return HumanCommand(force_n=self._last_force, pause=pause, connected=False)

    def _connected_command(self, pressed_raw: set[int]) -> HumanCommand:
        lay = self._layout
        assert lay is not None
        force = stick_to_force(self.stick_value(), self.cfg, self.force_max_n)
        self._last_force = force
        state = self._button_state()
        events = {
            w: (state[w] and not self._prev[w]) or getattr(lay, w) in pressed_raw
            for w in ("confirm", "end_early", "pause")
        }
        self._prev = state
        return HumanCommand(
            force_n=force, confirm=events["confirm"], end_early=events["end_early"], pause=events["pause"]
        )


#: this module's ``--device`` kind (collected by :mod:`coadapt_study.human.device_registry`)
KIND = DeviceKind(
    name="ps4",
    grammar="ps4",
    argument=Argument.NONE,
    description="a DualShock 4 pad (pygame/SDL): the right stick presses, the pad rumbles",
    needs="the pad over USB or Bluetooth (`coadapt devices` lists what SDL sees)",
    needs_tick=False,
    factory=lambda _arg, cfg, _tick: DualShockDevice(cfg.dualshock, cfg.force_max_n),
)
