"""The participant's display in the browser: the scene's state streamed for the page to draw.

:class:`WebDisplay` stands where :class:`~coadapt_study.display.StudyDisplay` stands in a local session
(the human channel calls :meth:`WebDisplay.draw` at the agent rate), but instead of rendering it sends a
``scene`` message: the robot's links in the side view (x, z of each body of the arm and tool, m), the tool
tip, the work surface's height and extent, the red contact sphere when there is contact, and the panel's
:class:`~coadapt_study.display.state.DisplayState` (the participant's input, the running dominance, the
episode counter, the prompt). Before the plant's first step there is no pose yet (the first trial sets
it), so no arm is sent. The page draws it on a canvas with ``requestAnimationFrame`` at the
monitor's rate (≥ 30 fps), interpolating between the 50 Hz states.

Streaming the state, not frames (measured on the shipped scene): one state is about 0.5 kB of JSON
(25 kB/s at 50 Hz); a JPEG frame of the local window's scene panel (640 x 720, quality 80) is about
21 kB, and its MuJoCo render plus encoding took 660 ms (median of 20) on the 2-core test machine with
software EGL and no GPU, so server-rendered frames at 50 Hz would need a GPU per session. The page's
drawing is a schematic side view, not the MuJoCo render: the participant sees what the paper's
Channel-2 shows (robot, surface, contact sphere, input bar, dominance), never the force error.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from coadapt_study.display.state import DisplayState
from coadapt_study.sim.scene import TABLE_GEOM, TIP_SITE


def _r(value: float) -> float:
    return round(float(value), 4)


class WebDisplay:
    """Sends the scene's state (see the module docstring) through ``send``.

    Args:
        model: the plant's MuJoCo model (the arm's bodies and the surface are looked up once).
        marker_mocap: the contact marker's mocap index (``plant.marker_mocap``).
        send: sends one JSON-able message to the page.
    """

    #: A web display never renders on a thread of its own: the page draws.
    threaded = False

    def __init__(
        self, model: mujoco.MjModel, marker_mocap: int, send: Callable[[dict[str, Any]], None]
    ) -> None:
        self.send = send
        tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
        tip_body = int(model.site_bodyid[tip])
        root = int(model.body_rootid[tip_body])
        self._bodies = [b for b in range(1, model.nbody) if int(model.body_rootid[b]) == root]
        self._tip = tip
        table = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, TABLE_GEOM)
        pos, size = model.geom_pos[table], model.geom_size[table]
        self._surface = {"z": _r(pos[2] + size[2]), "x0": _r(pos[0] - size[0]), "x1": _r(pos[0] + size[0])}
        self._marker = marker_mocap
        self.frames_drawn = 0
        self.frames_dropped = 0
        self.screenshots_saved: set[Any] = set()
        self.quit_requested = False

    def scene(self, data: mujoco.MjData, state: DisplayState) -> dict[str, Any]:
        """The ``scene`` message for ``data`` and ``state``."""
        xs: np.ndarray = data.xpos[self._bodies]
        posed = bool(xs.any())  # False before the plant's first step: no pose to draw yet
        tip = data.site_xpos[self._tip]
        marker = data.mocap_pos[self._marker]
        return {
            "type": "scene",
            "t": round(float(data.time), 4),
            "links": [[_r(p[0]), _r(p[2])] for p in xs] if posed else [],
            "tip": [_r(tip[0]), _r(tip[2])] if posed else None,
            "marker": [_r(marker[0]), _r(marker[2])] if marker[2] > -0.5 else None,
            "surface": self._surface,
            "state": dataclasses.asdict(state),
        }

    def draw(self, data: mujoco.MjData, state: DisplayState) -> None:
        """Send the scene for this tick (the human channel's call at the agent rate)."""
        self.send(self.scene(data, state))
        self.frames_drawn += 1

    def pump(self) -> list[Any]:
        """No window events: the page's inputs arrive as messages."""
        return []

    def close(self) -> None:
        """Nothing to release."""
