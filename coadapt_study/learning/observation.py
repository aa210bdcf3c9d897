"""The agent's observation: the paper's state vector, scaled and laid out in one table.

| index (Tasks 1-2) | content | unit before scaling | divisor |
|---|---|---|---|
| 0-2   | tool-tip position minus the task's start point (x, y, z) | m | ``position_m`` |
| 3-6   | tool orientation, unit quaternion (w, x, y, z), sign fixed so x >= 0 | - | 1 |
| 7-9   | tool linear velocity | m/s | ``linear_velocity_m_s`` |
| 10-12 | tool angular velocity | rad/s | ``angular_velocity_rad_s`` |
| 13-19 | estimated joint torques (the applied torques, 7 joints) | N m | the joint's limit |
| 20-22 | contact force on the tool (F/T sensor, weight-compensated, world axes) | N | ``force_n`` |
| 23-25 | contact torque about the sensor | N m | ``torque_nm`` |
| 26-28 | reference position minus the start point | m | ``position_m`` |
| 29    | reference contact force F_ref | N | ``force_n`` |
| 30    | episode phase t / T (progress along the reference) | - | 1 |
| 31-32 | previous action z^-1: the superposed command after the lag (or the AI's own) | - | 1 |

That is 33 entries, the paper's count, for Tasks 1-2. In Task 3 the previous action has six entries
(31-36), so the observation has 37: the paper states 33 for all tasks, which cannot hold when z^-1
carries all six actions; we keep all six rather than drop some. Every entry is clipped to
``[-clip, clip]``. At an episode start the previous action is 0 (mid-range).
"""

from __future__ import annotations

import numpy as np

from coadapt_study.protocol.learning import ObservationScale

BASE_DIM = 31  # everything before the previous action


def observation_dim(action_dim: int) -> int:
    """Length of the observation for an action of ``action_dim`` entries."""
    return BASE_DIM + action_dim


class ObservationBuilder:
    """Fills one preallocated observation vector (float32) per agent tick."""

    def __init__(self, scale: ObservationScale, action_dim: int, tau_max: np.ndarray, start_xyz: np.ndarray):
        self.s = scale
        self.dim = observation_dim(action_dim)
        self.tau_inv = 1.0 / np.asarray(tau_max, dtype=float)
        self.start = np.asarray(start_xyz, dtype=float).copy()
        self.obs = np.zeros(self.dim, dtype=np.float32)
        self._quat = np.zeros(4)

    def build(
        self,
        tip_pos: np.ndarray,
        tip_rot: np.ndarray,
        twist: np.ndarray,
        tau: np.ndarray,
        wrench: np.ndarray,
        ref_pos: np.ndarray,
        f_ref_n: float,
        phase: float,
        prev_action: np.ndarray,
    ) -> np.ndarray:
        """The observation (a new float32 array) for this tick's quantities (see the layout table)."""
        s, o = self.s, self.obs
        o[0:3] = (tip_pos - self.start) / s.position_m
        import mujoco  # here (once per tick, a dict lookup): observation_dim needs no simulator

        mujoco.mju_mat2Quat(self._quat, np.ascontiguousarray(tip_rot, dtype=float).reshape(-1))
        if self._quat[1] < 0.0:
            self._quat *= -1.0
        o[3:7] = self._quat
        o[7:10] = twist[:3] / s.linear_velocity_m_s
        o[10:13] = twist[3:] / s.angular_velocity_rad_s
        o[13:20] = tau * self.tau_inv
        o[20:23] = wrench[:3] / s.force_n
        o[23:26] = wrench[3:] / s.torque_nm
        o[26:29] = (ref_pos - self.start) / s.position_m
        o[29] = f_ref_n / s.force_n
        o[30] = phase
        o[31:] = prev_action
        np.clip(o, -s.clip, s.clip, out=o)
        return o.copy()
