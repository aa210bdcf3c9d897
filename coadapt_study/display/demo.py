"""A demonstration scene: the Task-1 start pose, pressed onto the table or held in the air.

Used by the README screenshot, the CLI's ``--screenshot`` option, the display benchmark and the tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coadapt_study.control.dynamics import RobotDynamics
from coadapt_study.control.ik import solve_tip_pose
from coadapt_study.control.impedance import OperationalSpaceImpedance
from coadapt_study.control.references import TOOL_DOWN, TaskTrajectory
from coadapt_study.display.state import PROMPT_RUNNING, DisplayState
from coadapt_study.protocol import Protocol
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


@dataclass
class DemoScene:
    """A plant under the impedance controller with a constant Cartesian force command.

    Attributes:
        plant: the MuJoCo plant.
        controller: the operational-space impedance controller.
        trajectory: the Task-1 reference.
        wrench_cmd: the commanded wrench (N, N m), world axes; edit ``wrench_cmd[2]`` to press or lift.
    """

    plant: MujocoPlant
    controller: OperationalSpaceImpedance
    trajectory: TaskTrajectory
    wrench_cmd: np.ndarray

    def step(self, n: int = 1) -> None:
        """Run ``n`` physics steps under the controller, then update the contact marker."""
        plant, ctl, traj = self.plant, self.controller, self.trajectory
        for _ in range(n):
            r = ctl.torque(plant.q, plant.qd, traj.sample(plant.data.time), self.wrench_cmd)
            plant.step(r.tau)
        plant.update_marker()


def build_demo_scene(in_contact: bool, settle_steps: int = DEMO_SETTLE_STEPS) -> DemoScene:
    """The default protocol's scene at the Task-1 start, pressed down (``in_contact``) or lifted."""
    p = Protocol()
    plant = MujocoPlant(p.robot, p.scene)
    dyn = RobotDynamics(plant.description)
    ctl = OperationalSpaceImpedance(dyn, p.controller, p.robot.torque_limits_nm)
    traj = TaskTrajectory(p.tasks.task1, plant.touch_height_m)
    plant.reset(solve_tip_pose(dyn, traj.start_position(), TOOL_DOWN, np.array(p.robot.posture_rad)))
    wrench = np.zeros(6)
    wrench[2] = DEMO_PRESS_N if in_contact else DEMO_LIFT_N
    scene = DemoScene(plant=plant, controller=ctl, trajectory=traj, wrench_cmd=wrench)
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
    from coadapt_study.display.window import StudyDisplay

    scene = build_demo_scene(in_contact)
    with StudyDisplay(scene.plant.model, width, height, headless=True) as display:
        display.draw(scene.plant.data, demo_state(in_contact))
        return display.screenshot(path)
