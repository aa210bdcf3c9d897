"""A demonstration scene: the Task-1 start pose, pressed onto the table or held in the air.

Used by the README screenshot, the CLI's ``--screenshot`` option, the display benchmark and the tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coadapt_study.display.state import PROMPT_RUNNING, DisplayState
from coadapt_study.display.window import StudyDisplay
from coadapt_study.loop import ControlLoop
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.sim.plant import MujocoPlant

#: The demo press command along z, N (-z presses down): the untrained mean press (150 N) plus the human's
#: full 100 N, ~62 N of contact force against the ~195 N stiffness pull of the paper's regime.
DEMO_PRESS_N = -250.0
#: The command that lifts the tool off the surface, N: a 100 N press, short of the ~195 N stiffness pull,
#: so the tool hovers ~0.2 m up (no press at all lets the spring fling the arm toward its unreachable
#: z reference; see docs/regime.md).
DEMO_LIFT_N = -100.0
#: Physics steps (1 kHz) run before a demo frame: 0.5 s, enough to settle into contact.
DEMO_SETTLE_STEPS = 500
#: The task whose start pose the scene shows.
DEMO_TASK = 1


@dataclass
class DemoScene:
    """The session's :class:`~coadapt_study.loop.ControlLoop` at the Task-1 start with a constant
    Cartesian force command (no env, no policy: the protocol's default stiffness).

    Attributes:
        loop: the control loop (plant, controller, Task-1 reference).
        wrench_cmd: the commanded external wrench (N, N m), world axes, +z up; edit ``wrench_cmd[2]`` to
            press or lift (applied at the next :meth:`step`).
    """

    loop: ControlLoop
    wrench_cmd: np.ndarray

    @property
    def plant(self) -> MujocoPlant:
        """The MuJoCo plant the display draws."""
        return self.loop.plant

    def step(self, n: int = 1) -> None:
        """Run ``n`` physics steps under the controller with ``wrench_cmd``; then update the marker."""
        self.loop.set_command(self.wrench_cmd)
        if n > 0:
            self.loop.substeps(n)
        self.loop.plant.update_marker()


def build_demo_scene(in_contact: bool, settle_steps: int = DEMO_SETTLE_STEPS) -> DemoScene:
    """The default protocol's scene at the Task-1 start, pressed down (``in_contact``) or lifted."""
    loop = ControlLoop(shipped_protocol())
    loop.reset(DEMO_TASK)
    wrench = np.zeros(6)
    wrench[2] = DEMO_PRESS_N if in_contact else DEMO_LIFT_N
    scene = DemoScene(loop=loop, wrench_cmd=wrench)
    scene.step(settle_steps)
    return scene


def demo_state(in_contact: bool) -> DisplayState:
    """A representative panel: episode 3 of 10 of Task 1, the participant pressing 62 N."""
    return DisplayState(
        human_force_n=62.0 if in_contact else 0.0,
        force_max_n=100.0,
        dominance=0.35,
        episode=3,
        episode_limit=10,
        task="Task 1: static press",
        prompt=PROMPT_RUNNING,
        contact=in_contact,
    )


def render_demo_screenshot(
    path: str | Path, in_contact: bool = True, width: int = 1280, height: int = 720
) -> Path:
    """Draw one headless frame of the demo scene and save it as PNG at ``path``; returns the path."""

    scene = build_demo_scene(in_contact)
    with StudyDisplay(scene.plant.model, width, height, headless=True) as display:
        display.draw(scene.plant.data, demo_state(in_contact))
        return display.screenshot(path)
