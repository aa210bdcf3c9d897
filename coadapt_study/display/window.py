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

**Threaded drawing** (``threaded=True``, what a paced session uses): rendering a frame takes about as long
as an agent tick on a CPU-only machine (llvmpipe), so drawing in the control loop would make ticks late.
Then :meth:`draw` only copies the plant's joint and marker positions into a snapshot (microseconds) and
shows the newest finished frame; a worker thread owns the MuJoCo renderer (its OpenGL context is made
current on that thread) and composes frames from the latest snapshot into a back buffer, swapped with the
front buffer under a lock. A frame the worker cannot finish in time is simply dropped: the display runs
at whatever rate the machine holds and the control loop never waits for it. The window itself (blit,
flip, events) stays on the calling thread, as SDL requires.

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
import threading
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
    "JOYAXISMOTION",
    "JOYBALLMOTION",
    "JOYHATMOTION",
    "JOYBUTTONDOWN",
    "JOYBUTTONUP",
    "JOYDEVICEADDED",
    "JOYDEVICEREMOVED",
    "CONTROLLERAXISMOTION",
    "CONTROLLERBUTTONDOWN",
    "CONTROLLERBUTTONUP",
    "CONTROLLERDEVICEADDED",
    "CONTROLLERDEVICEREMOVED",
    "CONTROLLERDEVICEREMAPPED",
    "CONTROLLERTOUCHPADDOWN",
    "CONTROLLERTOUCHPADMOTION",
    "CONTROLLERTOUCHPADUP",
    "CONTROLLERSENSORUPDATE",
)


def _import_pygame() -> Any:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    # the pad is read even while the window lacks focus (see human.devices.base.pygame_with_events)
    os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
    # here, not at the top: pygame reads these variables at import
    import pygame

    return pygame


#: Nice increment of the drawing thread (and the rasteriser threads it starts): the control loop's thread
#: preempts it when both are runnable, so a busy CPU drops frames rather than delaying ticks.
DRAW_THREAD_NICE = 10
#: Rasteriser threads of Mesa's llvmpipe for a threaded display (the other cores run the control loop).
DRAW_RASTER_THREADS = 1
#: The interpreter's thread switch interval while a threaded display is open, s (Python's default is
#: 5 ms: a control thread that wakes from its sleep would wait that long for the drawing thread's GIL).
DRAW_SWITCH_INTERVAL_S = 0.0005


def _lower_this_thread_priority() -> None:
    """Raise the calling thread's nice value by DRAW_THREAD_NICE (Linux; elsewhere nothing happens)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        tid = threading.get_native_id()
        os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid) + DRAW_THREAD_NICE)
    except OSError:
        pass  # not permitted here: the thread runs at normal priority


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
        threaded: compose frames on a worker thread from snapshots (see the module docstring).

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
        threaded: bool = False,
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
        self.threaded = bool(threaded)
        # the front frame is read (window, screenshots) under this lock; uncontended without a worker
        self._lock = threading.Lock()
        self._snap_seq = 0  # snapshots handed to the worker (threaded mode)
        self._drawn = 0  # the snapshot sequence number of the front frame
        self._shot_request: Path | None = None
        #: Screenshots saved through :meth:`request_screenshot` (paths, in order).
        self.screenshots_saved: list[Path] = []
        #: Snapshots the worker skipped because a newer one arrived first (threaded mode).
        self.frames_dropped = 0

        _, _, sw, sh = self.layout.scene
        scale = min(render_scale, model.vis.global_.offwidth / sw, model.vis.global_.offheight / sh)
        rw, rh = max(1, round(sw * scale)), max(1, round(sh * scale))
        self.model = model
        self._worker: threading.Thread | None = None
        if self.threaded:
            self._start_worker(model, rw, rh, camera)
        else:
            self.renderer = SceneRenderer(model, rw, rh, camera)
        try:
            self._text = TextCache(pg)
            self._panel = Panel(pg, self.layout, self._text)
            self._frame = pg.Surface((width, height))
            self._back = pg.Surface((width, height)) if self.threaded else self._frame
            # a Surface over the renderer's buffer: no per-frame allocation or copy
            self._scene_src = pg.image.frombuffer(self.renderer.frame, (rw, rh), "RGB")
            self._scene_scaled = pg.Surface((sw, sh), 0, self._scene_src) if (rw, rh) != (sw, sh) else None
            if not self.headless:
                self._open_window(width, height, title)
        except BaseException:
            self.close()
            raise
        self._presented = 0

    # -- the worker (threaded mode) ---------------------------------------------------------------------
    def _start_worker(self, model: mujoco.MjModel, rw: int, rh: int, camera: str) -> None:
        """Start the drawing thread; it makes the renderer (and its GL context) on itself."""
        self._wake = threading.Condition(self._lock)
        self._stop = False
        self._pending: tuple[DisplayState, int] | None = None
        self._snap_qpos = np.zeros(model.nq)
        self._snap_mocap_pos = np.zeros((model.nmocap, 3))
        self._snap_mocap_quat = np.zeros((model.nmocap, 4))
        self._worker_data = mujoco.MjData(model)
        self._worker_error: BaseException | None = None
        ready = threading.Event()
        self.renderer = None  # type: ignore[assignment]
        self._saved_switch_interval = sys.getswitchinterval()
        sys.setswitchinterval(min(self._saved_switch_interval, DRAW_SWITCH_INTERVAL_S))

        # Mesa's software rasteriser (llvmpipe, the GL of a machine without a GPU) splits each frame over
        # every core; one thread leaves the other cores to the control loop (read when the first GL
        # context is made; no effect with a hardware GL driver)
        os.environ.setdefault("LP_NUM_THREADS", str(DRAW_RASTER_THREADS))

        def main() -> None:
            try:
                _lower_this_thread_priority()  # before the GL context: its rasteriser threads inherit it
                self.renderer = SceneRenderer(model, rw, rh, camera)
            except BaseException as exc:  # handed to the constructor's thread
                self._worker_error = exc
                ready.set()
                return
            ready.set()
            self._worker_loop()

        self._worker = threading.Thread(target=main, name="coadapt-display", daemon=True)
        self._worker.start()
        ready.wait()
        if self._worker_error is not None:
            self._worker.join()
            self._worker = None
            sys.setswitchinterval(self._saved_switch_interval)
            raise self._worker_error

    def _worker_loop(self) -> None:
        data = self._worker_data
        model = self.model
        seen = 0
        try:
            while True:
                with self._wake:
                    while not self._stop and self._snap_seq == seen:
                        self._wake.wait()
                    if self._stop:
                        return
                    self.frames_dropped += self._snap_seq - seen - 1
                    seen = self._snap_seq
                    assert self._pending is not None
                    state = self._pending[0]
                    data.qpos[:] = self._snap_qpos
                    data.mocap_pos[:] = self._snap_mocap_pos
                    data.mocap_quat[:] = self._snap_mocap_quat
                mujoco.mj_kinematics(model, data)
                mujoco.mj_camlight(model, data)
                self._compose(data, state, self._back)
                with self._lock:
                    self._frame, self._back = self._back, self._frame
                    self._frame_count += 1
                    self._drawn = seen
                self._save_requested()
                self.fps_meter.tick()
        except BaseException as exc:  # reported by the next draw() on the caller's thread
            self._worker_error = exc
        finally:
            if self.renderer is not None:
                self.renderer.close()
                self.renderer = None  # type: ignore[assignment]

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

        In threaded mode the scene of ``data`` is only snapshotted (joint and marker positions) and drawn
        by the worker; the newest finished frame is shown and returned (see the module docstring).
        """
        if self.threaded:
            return self._submit(data, state)
        if self.renderer is None:
            raise DisplayError("draw() on a closed StudyDisplay")
        self._compose(data, state, self._frame)
        self._save_requested()
        t = time.perf_counter()
        self._present_frame()
        self.last_timing = FrameTiming(
            self.last_timing.render_ms, self.last_timing.compose_ms + 1e3 * (time.perf_counter() - t)
        )
        self.fps_meter.tick()
        self._frame_count += 1
        return self._frame

    def _compose(self, data: mujoco.MjData, state: DisplayState, frame: Any) -> None:
        """Render the scene of ``data`` and draw the panel of ``state`` into ``frame``."""
        t0 = time.perf_counter()
        self.renderer.render(data)
        t1 = time.perf_counter()
        if self._scene_scaled is None:
            frame.blit(self._scene_src, (0, 0))
        else:
            self._pg.transform.scale(self._scene_src, self._scene_scaled.get_size(), self._scene_scaled)
            frame.blit(self._scene_scaled, (0, 0))
        self._panel.draw(frame, state)
        self.last_timing = FrameTiming(1e3 * (t1 - t0), 1e3 * (time.perf_counter() - t1))

    def _submit(self, data: mujoco.MjData, state: DisplayState) -> Any:
        """Threaded mode: hand the worker a snapshot, show the newest finished frame."""
        if self._worker is None or not self._worker.is_alive():
            if self._worker_error is not None:
                raise DisplayError(
                    f"the display thread failed: {self._worker_error!r}"
                ) from self._worker_error
            raise DisplayError("draw() on a closed StudyDisplay")
        with self._wake:
            self._snap_qpos[:] = data.qpos
            self._snap_mocap_pos[:] = data.mocap_pos
            self._snap_mocap_quat[:] = data.mocap_quat
            self._snap_seq += 1
            self._pending = (state, self._snap_seq)
            self._wake.notify()
        if self._frame_count != self._presented:
            self._present_frame()
        return self._frame

    def _present_frame(self) -> None:
        """Copy the front frame to the window (if any) and flip."""
        if self._window is None:
            self._presented = self._frame_count
            return
        with self._lock:
            self._window.blit(self._frame, (0, 0))
            self._presented = self._frame_count
        self._pg.display.flip()

    def wait_for_frame(self, timeout_s: float = 5.0) -> bool:
        """Threaded mode: wait until the worker has drawn the latest snapshot (for screenshots and tests);
        True when it has. Immediate in synchronous mode."""
        if not self.threaded:
            return True
        deadline = time.perf_counter() + timeout_s
        while time.perf_counter() < deadline:
            with self._lock:
                if self._drawn == self._snap_seq:  # every snapshot handed over has been drawn
                    return True
            if self._worker is None or not self._worker.is_alive():
                return False
            time.sleep(0.002)
        return False

    def show(self, paint: Callable[[Any], T]) -> T:
        """Let ``paint(frame)`` draw the whole frame (a participant page, no scene), then show it.

        Returns what ``paint`` returned. Counts as a drawn frame (screenshots, :attr:`frames_drawn`).
        """
        if self.renderer is None:
            raise DisplayError("show() on a closed StudyDisplay")
        self.wait_for_frame()  # the drawing thread (if any) is idle: it swaps no buffer under the page
        with self._lock:
            result = paint(self._frame)
            self._frame_count += 1
            self._drawn = self._snap_seq
        self._save_requested()
        self._present_frame()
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
        self.wait_for_frame()
        with self._lock:
            return np.ascontiguousarray(self._pg.surfarray.array3d(self._frame).transpose(1, 0, 2))

    def request_screenshot(self, path: str | Path) -> None:
        """Save the *next* frame drawn as PNG at ``path``, on the drawing thread: the caller (the control
        loop) does not wait. The path is appended to :attr:`screenshots_saved` once it is written."""
        path = Path(path)
        if path.suffix.lower() != ".png":
            raise DisplayError(f"screenshot path must end in .png, got {path}")
        self._shot_request = path

    def _save_requested(self) -> None:
        path, self._shot_request = self._shot_request, None
        if path is None:
            return
        path.parent.mkdir(parents=True, exist_ok=True)
        self._pg.image.save(self._frame, str(path))
        self.screenshots_saved.append(path)

    def screenshot(self, path: str | Path) -> Path:
        """Save the last frame as PNG at ``path`` (parent folders are created); returns the path."""
        if self._frame_count == 0:
            raise DisplayError(f"screenshot({path}): nothing drawn yet; call draw() first")
        path = Path(path)
        if path.suffix.lower() != ".png":
            raise DisplayError(f"screenshot path must end in .png, got {path}")
        path.parent.mkdir(parents=True, exist_ok=True)
        self.wait_for_frame()
        with self._lock:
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
        if self._worker is not None:
            with self._wake:
                self._stop = True
                self._wake.notify()
            self._worker.join()
            self._worker = None
            sys.setswitchinterval(self._saved_switch_interval)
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
