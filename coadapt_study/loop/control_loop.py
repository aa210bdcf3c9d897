"""One object that owns the plant, the controller's model, the controller and the task reference.

It is the seam between the control layers (``sim/``, ``control/``) and everything that acts at the
agent's rate (the gymnasium env, the benchmarks, the display demo). Per physics step it samples the
reference, computes the torque and steps MuJoCo; nothing else runs in that loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from coadapt_study.control.dynamics import RobotDynamics
from coadapt_study.control.ik import solve_tip_pose
from coadapt_study.control.impedance import OperationalSpaceImpedance, TickResult
from coadapt_study.control.references import TaskTrajectory
from coadapt_study.protocol.schema import Protocol
from coadapt_study.sim.plant import MujocoPlant


@dataclass(slots=True)
class LoopStats:
    """Counters over a batch of substeps."""

    ticks: int = 0
    saturated_ticks: int = 0  # ticks where at least one joint torque hit its limit


class ControlLoop:
    """Plant + controller + reference for one protocol. Forces in N (+z up), stiffness in 1/s^2."""

    def __init__(self, protocol: Protocol) -> None:
        self.protocol = protocol
        self.plant = MujocoPlant(protocol.robot, protocol.scene)
        self.dynamics = RobotDynamics(self.plant.description)
        self.controller = OperationalSpaceImpedance(
            self.dynamics, protocol.controller, protocol.robot.torque_limits_nm
        )
        self.dt = self.plant.dt
        plant = self.plant
        self.F_ext = np.zeros(6)
        # the controller's hot path reads q, q_dot and F_ext and writes tau into MuJoCo's qfrc_applied
        self.controller.bind(plant.q, plant.qd, self.F_ext, plant.data.qfrc_applied[: plant.nq])
        self.trajectory: TaskTrajectory | None = None
        self.t = 0.0  # simulated time since the episode start, s
        self.last: TickResult | None = None
        self._q0_cache: dict[tuple, np.ndarray] = {}
        self._seed_posture = np.array(protocol.robot.posture_rad)

    def start_posture(
        self,
        task: int,
        z_offset_m: float | None = None,
        in_air: bool = False,
        start_offset_xy_m: tuple[float, float] = (0.0, 0.0),
    ) -> np.ndarray:
        """Joint positions (rad) with the tip at the task's start (touching, or at z_ref if in_air),
        shifted by ``start_offset_xy_m`` (m). Solutions are cached per start."""
        key = (task, z_offset_m if in_air else None, in_air, start_offset_xy_m)
        if key not in self._q0_cache:
            traj = TaskTrajectory(self.protocol.tasks.get(task), self.plant.touch_height_m, z_offset_m)
            target = traj.sample(0.0).pos.copy() if in_air else traj.start_position()
            target[:2] += start_offset_xy_m
            seed = self._seed_posture
            if start_offset_xy_m != (0.0, 0.0):  # start from the nominal solution: same branch, fast
                seed = self.start_posture(task, z_offset_m, in_air)
            self._q0_cache[key] = solve_tip_pose(self.dynamics, target, traj.sample(0.0).rot, seed)
            if len(self._q0_cache) > 256:
                self._q0_cache.pop(next(iter(self._q0_cache)))
        return self._q0_cache[key].copy()

    def reset(
        self,
        task: int,
        *,
        z_offset_m: float | None = None,
        in_air: bool = False,
        start_offset_xy_m: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        """Start an episode of ``task``: plant at rest at the start posture, t = 0.

        ``z_offset_m`` overrides the task's z offset; ``in_air`` starts the tip at z_ref instead of
        touching the surface (free-space tracking); ``start_offset_xy_m`` shifts the start (m) while
        the reference stays where the protocol puts it.
        """
        self.trajectory = TaskTrajectory(self.protocol.tasks.get(task), self.plant.touch_height_m, z_offset_m)
        self.controller.set_trajectory(self.trajectory)
        self.plant.reset(self.start_posture(task, z_offset_m, in_air, start_offset_xy_m))
        self.t = 0.0
        self.F_ext[:] = 0.0
        self.last = None

    def set_command(
        self, F_ext: np.ndarray | None = None, stiffness_xyz: tuple[float, float, float] | None = None
    ) -> None:
        """Set the external wrench (N, N m; world axes) and optionally the K_p diagonal (1/s^2)."""
        if F_ext is not None:
            self.F_ext[:] = F_ext
        if stiffness_xyz is not None:
            self.controller.set_stiffness(*stiffness_xyz)

    def substeps(self, n: int, stats: LoopStats | None = None) -> TickResult:
        """Run ``n`` control ticks (1 per physics step) with the current command; returns the last."""
        if self.trajectory is None:
            raise RuntimeError("ControlLoop.reset(task) must be called first")
        # the hot loop (what `coadapt bench control` times): the controller reads the plant's state
        # and the command by address, evaluates the reference at t and writes tau into MuJoCo's
        # applied forces, so only the tick and mj_step remain here
        model, data, mj_step, tick, dt = (
            self.plant.model,
            self.plant.data,
            mujoco.mj_step,
            self.controller.tick,
            self.dt,
        )
        t = self.t
        n_sat = 0
        saturated = 0
        for _ in range(n):
            n_sat = tick(t)
            mj_step(model, data)
            t += dt
            if n_sat:
                saturated += 1
        self.t = t
        if stats is not None:
            stats.ticks += n
            stats.saturated_ticks += saturated
        if n == 0 and self.last is not None:
            return self.last
        self.last = self.controller.result(n_sat)
        return self.last
