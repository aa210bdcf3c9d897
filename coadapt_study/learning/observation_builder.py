"""Fills the agent's observation (the layout of :mod:`coadapt_study.learning.observation`) per tick."""

from __future__ import annotations

import mujoco
import numpy as np

from coadapt_study.learning.observation import observation_dim
from coadapt_study.protocol.learning import ObservationScale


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
