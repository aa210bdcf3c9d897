"""Inverse kinematics for start poses: place the tool tip at a point with the tool pointing down."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coadapt_study.control.dynamics import LWA, RobotDynamics
from coadapt_study.errors import SimulationDivergedError


def solve_tip_pose(
    dyn: RobotDynamics,
    target_pos: np.ndarray,
    target_rot: np.ndarray,
    q_seed: np.ndarray,
    *,
    tol_m: float = 1e-6,
    max_iter: int = 500,
    damping: float = 1e-4,
    posture_gain: float = 0.05,
) -> np.ndarray:
    """Joint positions (rad) putting the tip at ``target_pos`` (m) with rotation ``target_rot``.

    Damped least squares on the 6-D pose error with a secondary task pulling toward ``q_seed``
    (so the posture, e.g. elbow up, follows the seed). Raises SimulationDivergedError when unreachable.
    """
    model, data = dyn.model, dyn.data
    q = np.asarray(q_seed, dtype=float).copy()
    target = pin.SE3(np.asarray(target_rot, dtype=float), np.asarray(target_pos, dtype=float))
    err = np.zeros(6)
    for it in range(max_iter):
        # the posture pull is released for the last iterations so it cannot bias the residual
        gain = posture_gain if it < max_iter // 2 else 0.0
        pin.framesForwardKinematics(model, data, q)
        cur = data.oMf[dyn.tip_id]
        err[:3] = target.translation - cur.translation
        err[3:] = pin.log3(target.rotation @ cur.rotation.T)
        if np.linalg.norm(err) < tol_m:
            return q
        pin.computeJointJacobians(model, data, q)
        J = pin.getFrameJacobian(model, data, dyn.tip_id, LWA)
        JJt = J @ J.T + damping * np.eye(6)
        Jpinv = J.T @ np.linalg.inv(JJt)
        dq = Jpinv @ err + (np.eye(dyn.nv) - Jpinv @ J) @ (gain * (q_seed - q))
        q = np.clip(q + dq, dyn.q_lower + 1e-3, dyn.q_upper - 1e-3)
    raise SimulationDivergedError(
        f"inverse kinematics did not reach tip position {np.round(target_pos, 4).tolist()} m "
        f"(residual {np.linalg.norm(err):.2e})"
    )
