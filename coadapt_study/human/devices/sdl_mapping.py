"""Which joystick is the PS4 pad, and which raw SDL indices its configured axis and buttons are.

SDL names a game controller's inputs (``righty``, ``a``, ``dpup`` ...) and maps each to a raw joystick
index per pad model (``"righty": "a3"``). The protocol's ``DualShockConfig`` names inputs by SDL's
game-controller enum; :func:`resolve_layout` and :func:`resolve_menu_layout` turn them into raw indices
through the pad's mapping (or take them as raw indices when the mapping is off or unknown). A pad is
selected by its USB vendor id in the SDL GUID or by its name (:func:`pad_matches`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from coadapt_study.human.devices.base import MenuAction, pygame_with_events
from coadapt_study.protocol.human import DualShockConfig

#: SDL game-controller axis and button names, in SDL's enum order (the indices of ``DualShockConfig``).
SDL_CONTROLLER_AXES = ("leftx", "lefty", "rightx", "righty", "lefttrigger", "righttrigger")
SDL_CONTROLLER_BUTTONS = (
    "a",
    "b",
    "x",
    "y",
    "back",
    "guide",
    "start",
    "leftstick",
    "rightstick",
    "leftshoulder",
    "rightshoulder",
    "dpup",
    "dpdown",
    "dpleft",
    "dpright",
    "misc1",
    "paddle1",
    "paddle2",
    "paddle3",
    "paddle4",
    "touchpad",
)
_DPAD = (
    ("dpup", MenuAction.UP),
    ("dpdown", MenuAction.DOWN),
    ("dpleft", MenuAction.LEFT),
    ("dpright", MenuAction.RIGHT),
)


def guid_vendor_product(guid: str) -> tuple[int, int] | None:
    """USB vendor and product id encoded in an SDL joystick GUID string (32 hex digits), or None.

    SDL >= 2.0.6 GUIDs are eight little-endian uint16 words: bus, CRC, vendor, 0, product, 0, version, driver;
    other layouts (no USB ids known) give None.
    """
    try:
        raw = bytes.fromhex(guid)
    except ValueError:
        return None
    if len(raw) != 16:
        return None
    words = [int.from_bytes(raw[i : i + 2], "little") for i in range(0, 16, 2)]
    if words[3] != 0 or words[5] != 0 or words[2] == 0:
        return None
    return words[2], words[4]


def pad_matches(name: str, guid: str, cfg: DualShockConfig) -> bool:
    """True when a pad is selected by ``cfg``: its GUID's vendor id or its name matches."""
    ids = guid_vendor_product(guid)
    if ids is not None and ids[0] == cfg.vendor_id:
        return True
    return re.search(cfg.name_pattern, name) is not None


@dataclass(frozen=True, slots=True)
class PadInfo:
    """One joystick as SDL sees it."""

    index: int
    name: str
    guid: str
    vendor_id: int | None
    product_id: int | None
    axes: int
    buttons: int
    hats: int
    matches: bool


def list_pads(cfg: DualShockConfig) -> list[PadInfo]:
    """Every joystick SDL sees, with whether it matches the PS4 selection of ``cfg``."""
    pygame = pygame_with_events()
    pygame.event.pump()
    pads = []
    for index in range(pygame.joystick.get_count()):
        joy = pygame.joystick.Joystick(index)
        guid = joy.get_guid()
        ids = guid_vendor_product(guid)
        pads.append(
            PadInfo(
                index=index,
                name=joy.get_name(),
                guid=guid,
                vendor_id=ids[0] if ids else None,
                product_id=ids[1] if ids else None,
                axes=joy.get_numaxes(),
                buttons=joy.get_numbuttons(),
                hats=joy.get_numhats(),
                matches=pad_matches(joy.get_name(), guid, cfg) if cfg.index is None else index == cfg.index,
            )
        )
    return pads


def parse_binding(binding: str | None, kind: str) -> tuple[int, bool] | None:
    """``"a3"``, ``"+a3"``, ``"a3~"`` → (3, inverted?) for kind ``"a"``; None for other bindings (hats...)."""
    if not binding:
        return None
    inverted = binding.endswith("~")
    body = binding.rstrip("~").lstrip("+-")
    if len(body) < 2 or body[0] != kind or not body[1:].isdigit():
        return None
    return int(body[1:]), inverted


def controller_mapping(index: int) -> dict[str, str]:
    """SDL's game-controller mapping of device ``index`` (``{"righty": "a3", "a": "b0", ...}``), or {}."""
    try:
        # pygame through pygame_with_events first; _sdl2 is experimental: a pygame without it is handled
        from pygame._sdl2 import controller

        if not controller.get_init():
            controller.init()
        if not controller.is_controller(index):
            return {}
        pad = controller.Controller(index)
        mapping = dict(pad.get_mapping())
        pad.quit()
    except (
        ImportError,
        AttributeError,
        RuntimeError,
    ):  # pygame._sdl2 is experimental: use configured indices
        return {}
    return {str(k): str(v) for k, v in mapping.items()}


@dataclass(frozen=True, slots=True)
class PadLayout:
    """Raw joystick indices of the opened pad."""

    axis: int
    axis_sign: float
    confirm: int
    end_early: int
    pause: int


def resolve_layout(cfg: DualShockConfig, mapping: dict[str, str]) -> PadLayout:
    """Raw indices for the configured SDL game-controller axis/buttons, through ``mapping`` when allowed."""
    use = cfg.resolve_from_mapping and bool(mapping)

    def axis() -> tuple[int, float]:
        if use and cfg.axis < len(SDL_CONTROLLER_AXES):
            parsed = parse_binding(mapping.get(SDL_CONTROLLER_AXES[cfg.axis]), "a")
            if parsed is not None:
                return parsed[0], -1.0 if parsed[1] else 1.0
        return cfg.axis, 1.0

    def button(index: int) -> int:
        if use and index < len(SDL_CONTROLLER_BUTTONS):
            parsed = parse_binding(mapping.get(SDL_CONTROLLER_BUTTONS[index]), "b")
            if parsed is not None:
                return parsed[0]
        return index

    raw_axis, sign = axis()
    b = cfg.buttons
    return PadLayout(raw_axis, sign, button(b.confirm), button(b.end_early), button(b.pause))


@dataclass(frozen=True, slots=True)
class MenuLayout:
    """Raw joystick indices used on pages: confirm / back buttons, d-pad buttons, left stick axes."""

    confirm: int
    back: int | None
    dpad: tuple[tuple[int, MenuAction], ...]  # raw button -> move (empty when the d-pad is a hat)
    stick_x: int
    stick_y: int


def resolve_menu_layout(cfg: DualShockConfig, mapping: dict[str, str], confirm: int) -> MenuLayout:
    """Raw indices for page navigation, through SDL's mapping when allowed (``confirm`` already resolved)."""
    use = cfg.resolve_from_mapping and bool(mapping)

    def bound(name: str, kind: str, default: int) -> int | None:
        if use:
            parsed = parse_binding(mapping.get(name), kind)
            return parsed[0] if parsed is not None else None
        return default

    back = (
        bound(SDL_CONTROLLER_BUTTONS[cfg.buttons.back], "b", cfg.buttons.back)
        if (cfg.buttons.back < len(SDL_CONTROLLER_BUTTONS))
        else cfg.buttons.back
    )
    dpad = []
    for name, action in _DPAD:
        raw = bound(name, "b", SDL_CONTROLLER_BUTTONS.index(name))
        if raw is not None:
            dpad.append((raw, action))
    sx = bound("leftx", "a", 0)
    sy = bound("lefty", "a", 1)
    return MenuLayout(confirm, back, tuple(dpad), 0 if sx is None else sx, 1 if sy is None else sy)
