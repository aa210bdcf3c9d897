"""A virtual PS4 pad inside SDL, for tests and headless demos (``coadapt devices --virtual``).

It uses pygame's own bundled SDL2 through ctypes (``SDL_JoystickAttachVirtualEx``, SDL >= 2.24; pygame-ce
or pygame, the library found by :func:`_sdl_library_candidates`), so the pad appears to pygame exactly like
a plugged-in DualShock 4: vendor 0x054c, product 0x09cc, name "Wireless Controller", 6 axes and 16 buttons
in SDL's game-controller order (right stick vertical = axis 3, ✕ = button 0, △ = 3, OPTIONS = 6). SDL gives
a virtual game controller an automatic mapping in that order.

Rumble commands that reach the pad (``SDL_JoystickRumble``, i.e. pygame's ``Joystick.rumble``) are recorded
as ``(low, high)`` uint16 pairs in :attr:`VirtualPad.rumble_log`. SDL only forwards a rumble to the driver
when the values change (a repeat merely extends the duration), and sends ``(0, 0)`` when a rumble expires.

Values set with :meth:`VirtualPad.set_axis` / :meth:`VirtualPad.set_button` take effect at SDL's next joystick
update, i.e. the next pygame event pump (every ``device.read()`` pumps).

Layout of ``SDL_VirtualJoystickDesc`` in SDL 2.24 - 2.30 (``SDL_VIRTUAL_JOYSTICK_DESC_VERSION`` 1, 88 bytes on
64-bit): eight Uint16 (version, type, naxes, nbuttons, nhats, vendor_id, product_id, padding), two Uint32
(button_mask, axis_mask), ``const char *name``, ``void *userdata`` and six callbacks (Update, SetPlayerIndex,
Rumble, RumbleTriggers, SetLED, SendEffect). There is no ``nballs`` field before SDL 3.
"""

from __future__ import annotations

import ctypes
import fnmatch
import glob
import os
from types import TracebackType
from typing import Self

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import pygame_with_events
from coadapt_study.protocol.human import SONY_VENDOR_ID

#: USB product id of the DualShock 4 v2 (CUH-ZCT2).
DS4_V2_PRODUCT_ID = 0x09CC
DS4_NAME = "Wireless Controller"
DS4_AXES = 6
DS4_BUTTONS = 16

_SDL_VIRTUAL_JOYSTICK_DESC_VERSION = 1
_SDL_JOYSTICK_TYPE_GAMECONTROLLER = 1
_SDL_MIN_VERSION = (2, 24, 0)
_AXIS_MIN, _AXIS_MAX = -32768, 32767

_UpdateFn = ctypes.CFUNCTYPE(None, ctypes.c_void_p)
_SetPlayerIndexFn = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int)
_RumbleFn = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_uint16, ctypes.c_uint16)
_SetLEDFn = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_uint8, ctypes.c_uint8, ctypes.c_uint8)
_SendEffectFn = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int)


class SDLVirtualJoystickDesc(ctypes.Structure):
    """``SDL_VirtualJoystickDesc`` of SDL 2.24 - 2.30 (version 1)."""

    _fields_ = (
        ("version", ctypes.c_uint16),
        ("type", ctypes.c_uint16),
        ("naxes", ctypes.c_uint16),
        ("nbuttons", ctypes.c_uint16),
        ("nhats", ctypes.c_uint16),
        ("vendor_id", ctypes.c_uint16),
        ("product_id", ctypes.c_uint16),
        ("padding", ctypes.c_uint16),
        ("button_mask", ctypes.c_uint32),
        ("axis_mask", ctypes.c_uint32),
        ("name", ctypes.c_char_p),
        ("userdata", ctypes.c_void_p),
        ("Update", _UpdateFn),
        ("SetPlayerIndex", _SetPlayerIndexFn),
        ("Rumble", _RumbleFn),
        ("RumbleTriggers", _RumbleFn),
        ("SetLED", _SetLEDFn),
        ("SendEffect", _SendEffectFn),
    )


#: File names of SDL2 builds: ``libSDL2-2.0.so.0`` (and auditwheel's ``libSDL2-2-<hash>.so``) on Linux,
#: ``libSDL2-2.0.0.dylib`` on macOS, ``SDL2.dll`` on Windows.
_SDL_NAME_PATTERNS = ("libSDL2-2*", "SDL2.dll")
#: Folders where pygame wheels bundle SDL, relative to the ``pygame`` package folder: the Linux wheels'
#: ``<site-packages>/pygame.libs`` (pygame) or ``pygame_ce.libs`` (pygame-ce), macOS's ``.dylibs``, and the
#: package folder itself (Windows).
_SDL_DIRS = (os.path.join(os.pardir, "pygame_ce.libs"), os.path.join(os.pardir, "pygame.libs"), ".dylibs", "")


def _is_sdl_file(path: str) -> bool:
    return any(fnmatch.fnmatch(os.path.basename(path), pattern) for pattern in _SDL_NAME_PATTERNS)


def _loaded_sdl_libraries(maps_path: str = "/proc/self/maps") -> list[str]:
    """SDL2 libraries already mapped into this process (Linux): after ``import pygame`` this is the very
    copy pygame uses, wherever its wheel put it. Empty where ``/proc`` is not available."""
    try:
        with open(maps_path, encoding="utf-8", errors="replace") as fh:
            paths = [line.split(None, 5)[-1].strip() for line in fh if "/" in line]
    except OSError:
        return []
    return list(dict.fromkeys(p for p in paths if p.startswith("/") and _is_sdl_file(p)))


def _sdl_library_candidates(pygame_dir: str, maps_path: str = "/proc/self/maps") -> list[str]:
    """pygame's bundled SDL2, best first: the SDL already loaded into the process (Linux), then the wheel's
    bundle folders next to the ``pygame`` package (``pygame_ce.libs``, ``pygame.libs``, ``.dylibs``, the
    package folder itself). A path is listed once."""
    found = _loaded_sdl_libraries(maps_path)
    for folder in _SDL_DIRS:
        for pattern in _SDL_NAME_PATTERNS:
            found.extend(sorted(glob.glob(os.path.normpath(os.path.join(pygame_dir, folder, pattern)))))
    unique: dict[str, str] = {}
    for path in found:
        unique.setdefault(os.path.realpath(path), path)
    return list(unique.values())


_sdl_cache: ctypes.CDLL | None = None
#: Callbacks handed to SDL stay alive for the whole process: SDL may call them until the pad is closed,
#: which can happen as late as ``pygame.quit()`` at exit, after a forgotten VirtualPad was collected.
_CALLBACKS_KEPT_ALIVE: list[object] = []


def load_pygame_sdl() -> ctypes.CDLL:
    """The SDL2 library pygame itself uses, with the virtual-joystick functions typed.

    Raises:
        DeviceError: the library cannot be found or is older than SDL 2.24.
    """
    global _sdl_cache
    if _sdl_cache is not None:
        return _sdl_cache
    pygame = pygame_with_events()
    version = tuple(pygame.get_sdl_version())
    if version < _SDL_MIN_VERSION:
        raise DeviceError(f"virtual pad needs SDL >= 2.24, pygame bundles SDL {'.'.join(map(str, version))}")
    pygame_dir = os.path.dirname(pygame.__file__)
    candidates = _sdl_library_candidates(pygame_dir)
    if not candidates:
        folders = ", ".join(os.path.normpath(os.path.join(pygame_dir, d)) for d in _SDL_DIRS)
        raise DeviceError(f"pygame's SDL2 library (libSDL2-2*, SDL2.dll) is not loaded nor in {folders}")
    lib = ctypes.CDLL(candidates[0])
    lib.SDL_JoystickAttachVirtualEx.argtypes = [ctypes.POINTER(SDLVirtualJoystickDesc)]
    lib.SDL_JoystickAttachVirtualEx.restype = ctypes.c_int
    lib.SDL_JoystickDetachVirtual.argtypes = [ctypes.c_int]
    lib.SDL_JoystickDetachVirtual.restype = ctypes.c_int
    lib.SDL_JoystickOpen.argtypes = [ctypes.c_int]
    lib.SDL_JoystickOpen.restype = ctypes.c_void_p
    lib.SDL_JoystickClose.argtypes = [ctypes.c_void_p]
    lib.SDL_JoystickClose.restype = None
    lib.SDL_JoystickInstanceID.argtypes = [ctypes.c_void_p]
    lib.SDL_JoystickInstanceID.restype = ctypes.c_int32
    lib.SDL_JoystickGetDeviceInstanceID.argtypes = [ctypes.c_int]
    lib.SDL_JoystickGetDeviceInstanceID.restype = ctypes.c_int32
    lib.SDL_NumJoysticks.argtypes = []
    lib.SDL_NumJoysticks.restype = ctypes.c_int
    lib.SDL_JoystickSetVirtualAxis.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int16]
    lib.SDL_JoystickSetVirtualAxis.restype = ctypes.c_int
    lib.SDL_JoystickSetVirtualButton.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint8]
    lib.SDL_JoystickSetVirtualButton.restype = ctypes.c_int
    lib.SDL_GetError.argtypes = []
    lib.SDL_GetError.restype = ctypes.c_char_p
    _sdl_cache = lib
    return lib


class VirtualPad:
    """A virtual DualShock 4 attached to pygame's SDL; records the rumble it receives.

    Use as a context manager or call :meth:`attach` / :meth:`detach`; it can be attached again after a
    detach (a new SDL device, as when a real pad is re-plugged). Axis values are in [-1, 1] with SDL's sign
    (stick up/forward is negative).
    """

    def __init__(
        self,
        name: str = DS4_NAME,
        vendor_id: int = SONY_VENDOR_ID,
        product_id: int = DS4_V2_PRODUCT_ID,
        naxes: int = DS4_AXES,
        nbuttons: int = DS4_BUTTONS,
    ) -> None:
        self.name = name
        self.vendor_id = vendor_id
        self.product_id = product_id
        self.naxes = naxes
        self.nbuttons = nbuttons
        #: Every ``(low, high)`` rumble (uint16, 0-65535) SDL forwarded to this pad, oldest first.
        self.rumble_log: list[tuple[int, int]] = []
        self._name_bytes = name.encode("utf-8")
        # ctypes callbacks and the description must outlive the attachment (SDL keeps pointers to them).
        self._rumble_cb = _RumbleFn(self._on_rumble)
        self._desc: SDLVirtualJoystickDesc | None = None
        self._handle: int | None = None
        self._instance_id: int | None = None

    @property
    def attached(self) -> bool:
        """True between :meth:`attach` and :meth:`detach`."""
        return self._handle is not None

    @property
    def instance_id(self) -> int | None:
        """SDL's instance id of the attached pad (``Joystick.get_instance_id()`` in pygame)."""
        return self._instance_id

    def device_index(self) -> int:
        """Current SDL device index of the attached pad (indices shift when other pads leave)."""
        lib = load_pygame_sdl()
        if self._instance_id is not None:
            for i in range(lib.SDL_NumJoysticks()):
                if lib.SDL_JoystickGetDeviceInstanceID(i) == self._instance_id:
                    return i
        raise DeviceError(f"virtual pad {self.name!r} is not attached")

    def attach(self) -> int:
        """Plug the pad in; returns its SDL device index. Raises :class:`DeviceError` if SDL refuses."""
        if self.attached:
            return self.device_index()
        lib = load_pygame_sdl()
        self._desc = SDLVirtualJoystickDesc(
            version=_SDL_VIRTUAL_JOYSTICK_DESC_VERSION,
            type=_SDL_JOYSTICK_TYPE_GAMECONTROLLER,
            naxes=self.naxes,
            nbuttons=self.nbuttons,
            nhats=0,
            vendor_id=self.vendor_id,
            product_id=self.product_id,
            name=self._name_bytes,
            Rumble=self._rumble_cb,
        )
        index = lib.SDL_JoystickAttachVirtualEx(ctypes.byref(self._desc))
        if index < 0:
            raise DeviceError(
                f"SDL_JoystickAttachVirtualEx failed: {lib.SDL_GetError().decode(errors='replace')}"
            )
        handle = lib.SDL_JoystickOpen(index)
        if not handle:
            lib.SDL_JoystickDetachVirtual(index)
            raise DeviceError(
                f"SDL_JoystickOpen({index}) failed: {lib.SDL_GetError().decode(errors='replace')}"
            )
        _CALLBACKS_KEPT_ALIVE.append(self._rumble_cb)
        self._handle = handle
        self._instance_id = lib.SDL_JoystickInstanceID(handle)
        pygame = pygame_with_events()
        if pygame.joystick.get_count() != lib.SDL_NumJoysticks():  # a second SDL copy, invisible to pygame
            self.detach()
            raise DeviceError("the SDL2 library loaded by ctypes is not the one pygame uses")
        return index

    def detach(self) -> None:
        """Unplug the pad (SDL sends ``JOYDEVICEREMOVED``). Safe to call twice."""
        if self._handle is None:
            return
        lib = load_pygame_sdl()
        index = self.device_index()
        lib.SDL_JoystickClose(self._handle)
        self._handle = None
        self._instance_id = None
        if lib.SDL_JoystickDetachVirtual(index) != 0:
            raise DeviceError(
                f"SDL_JoystickDetachVirtual({index}) failed: {lib.SDL_GetError().decode(errors='replace')}"
            )

    def set_axis(self, axis: int, value: float) -> None:
        """Set axis ``axis`` to ``value`` in [-1, 1] (SDL sign: stick forward is negative)."""
        if not (-1.0 <= value <= 1.0):
            raise DeviceError(f"virtual axis value must be in [-1, 1], got {value}")
        self._check_index("axis", axis, self.naxes)
        raw = min(_AXIS_MAX, max(_AXIS_MIN, round(value * 32768)))
        if load_pygame_sdl().SDL_JoystickSetVirtualAxis(self._require_handle(), axis, raw) != 0:
            raise DeviceError(f"SDL_JoystickSetVirtualAxis(axis={axis}) failed")

    def set_button(self, button: int, pressed: bool) -> None:
        """Press (True) or release (False) button ``button``."""
        self._check_index("button", button, self.nbuttons)
        if (
            load_pygame_sdl().SDL_JoystickSetVirtualButton(self._require_handle(), button, int(bool(pressed)))
            != 0
        ):
            raise DeviceError(f"SDL_JoystickSetVirtualButton(button={button}) failed")

    def __enter__(self) -> Self:
        self.attach()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.detach()

    def _on_rumble(self, _userdata: int | None, low: int, high: int) -> int:
        self.rumble_log.append((int(low), int(high)))
        return 0

    def _require_handle(self) -> int:
        if self._handle is None:
            raise DeviceError(f"virtual pad {self.name!r} is not attached; call attach() first")
        return self._handle

    def _check_index(self, what: str, index: int, count: int) -> None:
        if not 0 <= index < count:
            raise DeviceError(f"virtual pad has {count} {what}s (0..{count - 1}), got {what} {index}")
