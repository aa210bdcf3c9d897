"""The participant's live window: the rendered scene on the left, the panel on the right.

Usage from the session runner (it decides when to draw, e.g. every agent tick at 50 Hz)::

    with StudyDisplay(plant.model) as display, open_device(...) as device:
        ...
        for event in display.pump():           # window events; joystick events stay queued
            ...
        display.draw(plant.data, DisplayState(human_force_n=cmd.force_n, dominance=dom.value, ...))

Every frame is composed into one off-screen ``pygame.Surface`` (the same code with and without a window);
with a window that surface is then copied to the screen, so headless frames (``SDL_VIDEODRIVER=dummy``,
or ``headless=True``) are pixel-identical to the ones shown.

The window has a fixed size (not resizable, so no VIDEORESIZE handling).

Events: :meth:`pump` drains every event *except* joystick / game-controller events, which the PS4 device
reads itself with ``pygame.event.get(eventtype=...)``; draining the rest keeps SDL's queue from filling
up with mouse and window events during a long session. The keyboard device reads ``pygame.key.get_pressed()``,
which draining does not affect. Open the display before the input device (the keyboard device then
shares this window instead of opening its own) and close it after the device: closing a window stops
pygame's video subsystem, which the event queue depends on.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple, Self, TypeVar

import mujoco
import numpy as np

from coadapt_study.display.errors import DisplayError
from coadapt_study.display.fps import FpsMeter
from coadapt_study.display.layout import Layout
from coadapt_study.display.panel import Panel
from coadapt_study.display.renderer import SceneRenderer
from coadapt_study.display.state import DisplayState
from coadapt_study.display.text import TextCache
from coadapt_study.sim.scene import CAMERA

WINDOW_TITLE = "coadapt-study"
T = TypeVar("T")

_JOYSTICK_EVENT_NAMES = (
    "JOYAXISMOTION", "JOYBALLMOTION", "JOYHATMOTION", "JOYBUTTONDOWN", "JOYBUTTONUP", "JOYDEVICEADDED",
    "JOYDEVICEREMOVED", "CONTROLLERAXISMOTION", "CONTROLLERBUTTONDOWN", "CONTROLLERBUTTONUP",
    "CONTROLLERDEVICEADDED", "CONTROLLERDEVICEREMOVED", "CONTROLLERDEVICEREMAPPED", "CONTROLLERTOUCHPADDOWN",
    "CONTROLLERTOUCHPADMOTION", "CONTROLLERTOUCHPADUP", "CONTROLLERSENSORUPDATE",
)  # fmt: skip


def _import_pygame() -> Any:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    return pygame


def default_headless() -> bool:
    """True when no window should be shown: SDL's dummy/offscreen driver, or Linux without X/Wayland."""
    if os.environ.get("SDL_VIDEODRIVER", "").lower() in ("dummy", "offscreen"):
        return True
    return sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    )


class FrameTiming(NamedTuple):
    """Durations of the last :meth:`StudyDisplay.draw`, ms."""

    render_ms: float  # MuJoCo scene render (incl. the contact highlight)
    compose_ms: float  # scene blit, panel drawing and, with a window, the flip


class StudyDisplay:
    """The live display of one session (a context manager).

    Args:
        model: the study scene (``MujocoPlant.model``).
        width, height: window size, px.
        headless: draw off-screen only (no window); None = :func:`default_headless`.
        camera: the scene camera's name.
        render_scale: the scene is rendered at this fraction of its on-screen size and scaled up
            (1.0 = native; the size is also capped at the model's offscreen buffer).
        title: the window title.
        fps_window: frames averaged by :attr:`fps_meter`.

    Raises:
        DisplayError: no window can be opened, or no OpenGL context made for the scene.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int = 1280,
        height: int = 720,
        headless: bool | None = None,
        *,
        camera: str = CAMERA,
        render_scale: float = 1.0,
        title: str = WINDOW_TITLE,
        fps_window: int = 60,
    ) -> None:
        if not 0.1 <= render_scale <= 1.0:
            raise DisplayError(f"render_scale must be in [0.1, 1], got {render_scale}")
        self.layout = Layout.for_size(width, height)
        self.headless = default_headless() if headless is None else bool(headless)
        self.fps_meter = FpsMeter(fps_window)
        self.last_timing = FrameTiming(0.0, 0.0)
        #: Set by :meth:`pump` when the window's close button was used.
        self.quit_requested = False
        pg = _import_pygame()
        self._pg = pg
        self._window: Any = None
        self._frame_count = 0

        _, _, sw, sh = self.layout.scene
        scale = min(render_scale, model.vis.global_.offwidth / sw, model.vis.global_.offheight / sh)
        rw, rh = max(1, round(sw * scale)), max(1, round(sh * scale))
        self.renderer = SceneRenderer(model, rw, rh, camera)
        try:
            self._text = TextCache(pg)
            self._panel = Panel(pg, self.layout, self._text)
            self._frame = pg.Surface((width, height))
            # a Surface over the renderer's buffer: no per-frame allocation or copy
            self._scene_src = pg.image.frombuffer(self.renderer.frame, (rw, rh), "RGB")
            self._scene_scaled = pg.Surface((sw, sh), 0, self._scene_src) if (rw, rh) != (sw, sh) else None
            if not self.headless:
                self._open_window(width, height, title)
        except BaseException:
            self.renderer.close()
            raise

    def _open_window(self, width: int, height: int, title: str) -> None:
        pg = self._pg
        try:
            if not pg.display.get_init():
                pg.display.init()
            self._window = pg.display.set_mode((width, height))
        except pg.error as exc:
            raise DisplayError(
                f"cannot open a {width}x{height} window ({exc}); use headless=True or SDL_VIDEODRIVER=dummy"
            ) from exc
        pg.display.set_caption(title)

    # -- drawing ----------------------------------------------------------------------------------------
    def draw(self, data: mujoco.MjData, state: DisplayState) -> Any:
        """Render the scene of ``data`` and the panel of ``state``; returns the frame (a pygame.Surface).

        The returned surface is reused by the next call. With a window, the frame is also shown.
        """
        if self.renderer is None:
            raise DisplayError("draw() on a closed StudyDisplay")
        t0 = time.perf_counter()
        self.renderer.render(data)
        t1 = time.perf_counter()
        frame = self._frame
        if self._scene_scaled is None:
            frame.blit(self._scene_src, (0, 0))
        else:
            self._pg.transform.scale(self._scene_src, self._scene_scaled.get_size(), self._scene_scaled)
            frame.blit(self._scene_scaled, (0, 0))
        self._panel.draw(frame, state)
        if self._window is not None:
            self._window.blit(frame, (0, 0))
            self._pg.display.flip()
        t2 = time.perf_counter()
        self.last_timing = FrameTiming(1e3 * (t1 - t0), 1e3 * (t2 - t1))
        self.fps_meter.tick()
        self._frame_count += 1
        return frame

    def show(self, paint: Callable[[Any], T]) -> T:
        """Let ``paint(frame)`` draw the whole frame (a participant page, no scene), then show it.

        Returns what ``paint`` returned. Counts as a drawn frame (screenshots, :attr:`frames_drawn`).
        """
        if self.renderer is None:
            raise DisplayError("show() on a closed StudyDisplay")
        result = paint(self._frame)
        if self._window is not None:
            self._window.blit(self._frame, (0, 0))
            self._pg.display.flip()
        self._frame_count += 1
        return result

    @property
    def pygame(self) -> Any:
        """The pygame module the display draws with."""
        return self._pg

    @property
    def frame(self) -> Any:
        """The last drawn frame (a pygame.Surface, reused by every draw)."""
        return self._frame

    @property
    def frames_drawn(self) -> int:
        """Number of :meth:`draw` calls so far."""
        return self._frame_count

    def frame_array(self) -> np.ndarray:
        """A copy of the last frame as an (H, W, 3) uint8 array, top row first."""
        return np.ascontiguousarray(self._pg.surfarray.array3d(self._frame).transpose(1, 0, 2))

    def screenshot(self, path: str | Path) -> Path:
        """Save the last frame as PNG at ``path`` (parent folders are created); returns the path."""
        if self._frame_count == 0:
            raise DisplayError(f"screenshot({path}): nothing drawn yet; call draw() first")
        path = Path(path)
        if path.suffix.lower() != ".png":
            raise DisplayError(f"screenshot path must end in .png, got {path}")
        path.parent.mkdir(parents=True, exist_ok=True)
        self._pg.image.save(self._frame, str(path))
        return path

    # -- events -----------------------------------------------------------------------------------------
    def pump(self) -> list[Any]:
        """Drain and return pending non-joystick events (QUIT, KEYDOWN, KEYUP, window and mouse events).

        Joystick and game-controller events are left in the queue for the PS4 device. Sets
        :attr:`quit_requested` on QUIT. Returns [] when pygame's event system is not running (headless
        without an input device).
        """
        pg = self._pg
        if not pg.display.get_init():
            return []
        exclude = [getattr(pg, name) for name in _JOYSTICK_EVENT_NAMES if hasattr(pg, name)]
        events = pg.event.get(exclude=exclude)
        if any(e.type == pg.QUIT for e in events):
            self.quit_requested = True
        return events

    # -- lifetime ---------------------------------------------------------------------------------------
    def close(self) -> None:
        """Free the renderer and close the window (stops pygame's video subsystem). Safe to call twice."""
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None  # type: ignore[assignment]
        if self._window is not None:
            self._window = None
            self._pg.display.quit()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
