"""Map the agent's normalised actions to physical commands, and superpose the human's force.

Tasks 1-2 (2 actions): ``[z press, z stiffness]``. Task 3 (6 actions):
``[x force, y force, z press, x stiffness, y stiffness, z stiffness]``. Each entry in [-1, 1] maps
linearly onto its protocol range. The human's force enters the z press only:
``press = clip(press_AI + F_human, press_low, press_high)``, and the *executed* action is that press
written back into the normalised space, so the stored action and the applied force always agree.
The human's *shift* is that press before the bound clips it, in normalised units
(``2 F_human / (press_high - press_low)`` on the press entry, 0 elsewhere): the superposition before
clipping is ``action + shift``, as the policy's own sample is an action before the env clips it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coadapt_study.protocol.control import TasksConfig
from coadapt_study.protocol.learning import ActionConfig, Range


@dataclass(slots=True)
class Command:
    """The physical command of one agent tick (forces in N, stiffness in 1/s^2)."""

    press_ai_n: float  # the AI's z press, N (>= 0)
    human_n: float  # the human's press actually added, N
    press_n: float  # total z press after clipping, N
    force_x_n: float
    force_y_n: float
    stiffness: tuple[float, float, float]  # K_p x, y, z
    executed_action: np.ndarray  # normalised action that moved the robot
    human_shift: np.ndarray  # the human's press in normalised units before any clipping (module docstring)


def _to_phys(u: float, r: Range) -> float:
    return r.low + 0.5 * (u + 1.0) * (r.high - r.low)


def _to_norm(x: float, r: Range) -> float:
    return 2.0 * (x - r.low) / (r.high - r.low) - 1.0


class ActionMap:
    """Action layout and mapping for one task."""

    def __init__(
        self, task: int, actions: ActionConfig, tasks: TasksConfig, default_xy_stiffness: tuple[float, float]
    ):
        if task not in (1, 2, 3):
            raise ValueError(f"task must be 1, 2 or 3, got {task!r}")
        self.task = task
        self.cfg = actions
        self.six = task == 3
        self.dim = 6 if self.six else 2
        self.press_index = 2 if self.six else 0
        self.names = (
            ("force_x", "force_y", "press_z", "stiffness_x", "stiffness_y", "stiffness_z")
            if self.six
            else ("press_z", "stiffness_z")
        )
        self.default_xy_stiffness = default_xy_stiffness

    def command(self, action: np.ndarray, human_n: float = 0.0) -> Command:
        """Physical command for a normalised ``action`` (already clipped to [-1, 1]) plus the human press."""
        c = self.cfg
        i = self.press_index
        press_ai = _to_phys(float(action[i]), c.press_force_n)
        executed = np.array(action, dtype=np.float64, copy=True)
        shift = np.zeros(self.dim)
        if human_n != 0.0:
            shift[i] = 2.0 * human_n / (c.press_force_n.high - c.press_force_n.low)
            press = min(max(press_ai + human_n, c.press_force_n.low), c.press_force_n.high)
            executed[i] = min(max(_to_norm(press, c.press_force_n), -1.0), 1.0)
            added = press - press_ai
        else:
            press, added = press_ai, 0.0
        if self.six:
            fx = _to_phys(float(action[0]), c.lateral_force_n)
            fy = _to_phys(float(action[1]), c.lateral_force_n)
            k = (
                _to_phys(float(action[3]), c.stiffness_xy),
                _to_phys(float(action[4]), c.stiffness_xy),
                _to_phys(float(action[5]), c.stiffness_z),
            )
        else:
            fx = fy = 0.0
            k = (*self.default_xy_stiffness, _to_phys(float(action[1]), c.stiffness_z))
        return Command(press_ai, added, press, fx, fy, k, executed, shift)

    def normalised_press(self, press_n: float) -> float:
        """The normalised value of a z press (N), unclipped."""
        return _to_norm(press_n, self.cfg.press_force_n)
