"""The controller tick of :mod:`coadapt_study.control.impedance` written in plain numpy.

It is slower (about 30 numpy calls per tick) but reads like the equations; the tests check that the
compiled kernel and this version give the same torques. Not used in the hot loop.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from coadapt_study.control.impedance import OperationalSpaceImpedance, TickResult
from coadapt_study.control.references import ReferenceSample
from coadapt_study.errors import SimulationDivergedError


class NumpyOperationalSpaceImpedance(OperationalSpaceImpedance):
    """Same controller, same results, numpy algebra (a readable reference for the compiled kernel).

    It takes the tip Jacobian and its derivative from Pinocchio's frame routines directly, so the
    comparison also checks the kernel's shift of the WORLD Jacobian to the tip.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        n = self.dyn.nv
        self.de = np.zeros(6)
        self.a = np.zeros(6)
        self.twist = np.zeros(6)
        self.tau_nl = np.zeros(n)
        self.grad_xi = np.zeros(n)
        self._abs = np.zeros(n)
        self._eye6 = np.eye(6)
        self._mask = np.zeros(n, dtype=bool)

    def torque(
        self,
        q: np.ndarray,
        v: np.ndarray,
        ref: ReferenceSample,
        F_ext: np.ndarray | None = None,
    ) -> TickResult:
        """Joint torques (N m); see :meth:`OperationalSpaceImpedance.torque`."""
        if float(v @ v) > self.v2_max or not math.isfinite(float(q.sum())):
            raise SimulationDivergedError(
                f"joint state diverged: |q_dot| = {math.sqrt(float(v @ v)):.3g} rad/s"
            )
        dyn = self.dyn
        dyn.update(q, v)
        dyn.full_terms()
        J, Minv = dyn.J, dyn.Minv
        e, de = self.e, self.de

        # errors (bounded), eq. 2 inputs
        np.subtract(ref.pos, dyn.tip_pos, out=e[:3])
        e[3:] = pin.log3(ref.rot @ dyn.tip_rot.T)
        n_pos = math.sqrt(float(e[:3] @ e[:3]))
        if n_pos > self.e_pos_max:
            e[:3] *= self.e_pos_max / n_pos
        n_rot = math.sqrt(float(e[3:] @ e[3:]))
        if n_rot > self.e_rot_max:
            e[3:] *= self.e_rot_max / n_rot
        np.dot(J, v, out=self.twist)
        np.negative(self.twist, out=de)
        de[:3] += ref.vel

        a = self.a
        np.multiply(self.Kp, e, out=a)
        a += self.Kd * de
        a[:3] += ref.acc

        # eq. 3 with singularity damping
        Jw = dyn.J_world
        JJt = Jw @ Jw.T
        det = float(np.linalg.det(JJt))
        xi = math.sqrt(det) if det > 0.0 else 0.0
        A = J @ Minv  # J M^-1, 6x7
        L_inv = A @ J.T
        lam2 = 0.0
        if xi < self.xi0:
            lam2 = self.lam2_max * (1.0 - (xi / self.xi0) ** 2)
            L_inv += lam2 * self._eye6
        Lam = np.linalg.inv(L_inv)

        # eqs. 4, 2: F_tsk = Lambda (a + J M^-1 C q_dot - J_dot q_dot)
        a += A @ dyn.c
        a -= dyn.dJ @ v
        np.dot(Lam, a, out=self.F_tsk)
        F_cmd = self.F_cmd
        if F_ext is None:
            F_cmd[:] = self.F_tsk
        else:
            np.add(self.F_tsk, F_ext, out=F_cmd)
        tau_tsk = J.T @ F_cmd  # eq. 1

        # eq. 7 null-space torques
        tau_nl = self.tau_nl
        np.multiply(self.W, tau_tsk, out=tau_nl)
        tau_nl[:] = Minv @ tau_nl
        tau_nl *= -self.k1
        tau_nl -= self.k2 * v
        if xi > 0.0 and self.k3 != 0.0:
            B = np.linalg.solve(JJt, Jw)  # (J J^T)^-1 J
            np.dot(B.ravel(), dyn.H.reshape(-1, dyn.nv), out=self.grad_xi)  # sum_ij B_ij dJ_ij/dq_k
            tau_nl += (self.k3 * xi) * self.grad_xi
        tau_nl -= (2.0 * self.k4) * (q - self.q_mid) / self.q_range2
        dz = dyn.elbow_height - self.elbow_min
        if dz < 0.0:
            tau_nl -= (self.k5 * dz) * dyn.J_elbow_z
        tau_nl += self.tau_nl_extra

        # eqs. 5, 6: tau = tau_tsk + g + (tau_nl - J^T Lambda J M^-1 tau_nl)
        raw = self.tau_raw
        np.add(tau_tsk, dyn.g, out=raw)
        raw += tau_nl
        raw -= J.T @ (Lam @ (A @ tau_nl))
        if not math.isfinite(float(raw.sum())):
            raise SimulationDivergedError(f"controller torque is not finite: {raw}")
        np.abs(raw, out=self._abs)
        np.greater(self._abs, self.tau_max, out=self._mask)
        self.saturated[:] = self._mask
        n_sat = int(np.count_nonzero(self._mask))
        scale = 1.0
        if n_sat:
            r = raw - dyn.g
            bound = np.where(r > 0.0, self.tau_max, -self.tau_max)
            with np.errstate(divide="ignore", invalid="ignore"):
                s_j = np.where(r != 0.0, (bound - dyn.g) / r, 0.0)
            scale = max(0.0, float(np.min(np.where(self._mask, s_j, 1.0))))
        np.clip(dyn.g + scale * (raw - dyn.g), -self.tau_max, self.tau_max, out=self.tau)
        return TickResult(self.tau, self.F_tsk, F_cmd, self.saturated, n_sat, xi, lam2, scale)
