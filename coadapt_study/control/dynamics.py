"""The controller's robot model: Pinocchio built from the same prepared description as the simulator.

The controller's hot path (:meth:`~coadapt_study.control.impedance.OperationalSpaceImpedance.tick`)
calls three of Pinocchio's routines on this model's ``data`` -- ``crba`` (WORLD convention: M, joint
placements, WORLD Jacobian), ``nonLinearEffects`` and ``computeGeneralizedGravity`` -- and derives the
rest in its compiled kernel (see :mod:`coadapt_study.control.kernel.tick`).

:meth:`RobotDynamics.update` evaluates the same quantities with Pinocchio's dedicated routines, for the
numpy reference controller, the tests and tools, writing into preallocated arrays:

- ``Minv``: M(q)^-1 (7x7, full symmetric), from ``computeMinverse`` (ABA-based, no explicit inversion)
- ``g``: gravity torque g(q) (N m); ``c``: Coriolis/centrifugal torque C(q, q_dot) q_dot (N m)
- ``J``, ``dJ``: tool-tip Jacobian and its time derivative, 6x7, LOCAL_WORLD_ALIGNED (rows: linear
  velocity of the tip point in world axes, then angular velocity in world axes)
- ``tip_pos`` (m), ``tip_rot`` (3x3), ``elbow_height`` (m) and ``J_elbow_z`` (the elbow's dz/dq row)
- ``J_world`` and ``H``: the flange joint's WORLD-frame Jacobian and its kinematic Hessian
  ``H[:, j, k] = d J_world[:, j] / d q_k`` (6x7x7), for the manipulability gradient. The manipulability
  sqrt(det(J J^T)) is the same for the WORLD and the LOCAL_WORLD_ALIGNED tip Jacobian (they differ by a
  6x6 adjoint of determinant 1), so the gradient is taken from the WORLD Hessian Pinocchio provides.

Pinocchio's Python binding hands the 6x7x7 Hessian back with its memory order scrambled (an Eigen
column-major tensor read as row-major); :func:`_hessian_from_binding` restores it (checked against
finite differences in the tests).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coadapt_study.description import PandaDescription

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
WORLD = pin.ReferenceFrame.WORLD


def _hessian_from_binding(h: np.ndarray, out: np.ndarray) -> None:
    """Write the binding's scrambled (6, n, n) tensor into ``out`` in the order ``[row, j, k]``."""
    out[:] = np.reshape(np.ravel(h, order="C"), out.shape, order="F")


class RobotDynamics:
    """Pinocchio model and data of the Panda with its tool; one instance per controller."""

    def __init__(self, description: PandaDescription) -> None:
        self.description = description
        self.model = pin.buildModelFromXML(description.urdf_text)
        self.data = self.model.createData()
        self.nv = self.model.nv
        if self.nv != 7:
            raise ValueError(f"expected a 7-DoF arm, the prepared description has {self.nv} DoF")
        self.tip_id = self.model.getFrameId(description.tip_link)
        self.elbow_id = self.model.getFrameId(description.elbow_link)
        self.flange_joint_id = self.model.getJointId(description.arm_joints[-1])
        self.q_lower = self.model.lowerPositionLimit.copy()
        self.q_upper = self.model.upperPositionLimit.copy()
        self.effort_limit = self.model.effortLimit.copy()
        n = self.nv
        self.Minv = np.zeros((n, n))
        self.Minv_upper = np.zeros((n, n))
        self.g = np.zeros(n)
        self.nle = np.zeros(n)
        self.c = np.zeros(n)
        self.H_raw = np.zeros((6, n, n))
        self.J = np.zeros((6, n))
        self.dJ = np.zeros((6, n))
        self.H = np.zeros((6, n, n))
        self.J_world = np.zeros((6, n))
        self.tip_pos = np.zeros(3)
        self.tip_rot = np.eye(3)
        self.J_elbow_z = np.zeros(n)
        self.elbow_height = 0.0
        self._il = np.tril_indices(n, -1)

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Evaluate every term at joint positions ``q`` (rad) and velocities ``v`` (rad/s).

        The hot-path fields hold the arrays Pinocchio returns (no copies): ``J``, ``dJ``, ``J_world``,
        ``H_raw`` (binding order), ``Minv_upper`` (upper triangle valid), ``g``, ``nle`` (C q_dot + g),
        ``tip_pos``, ``tip_rot``, ``elbow_height``, ``J_elbow_z``. :meth:`full_terms` derives the
        symmetric M^-1, C q_dot and the ordered Hessian from them.
        """
        model, data = self.model, self.data
        pin.computeJointJacobiansTimeVariation(model, data, q, v)  # also forward kinematics + J
        pin.updateFramePlacements(model, data)
        self.J = pin.getFrameJacobian(model, data, self.tip_id, LWA)
        self.dJ = pin.getFrameJacobianTimeVariation(model, data, self.tip_id, LWA)
        self.J_world = pin.getJointJacobian(model, data, self.flange_joint_id, WORLD)
        pin.computeJointKinematicHessians(model, data)
        self.H_raw = pin.getJointKinematicHessian(model, data, self.flange_joint_id, WORLD)
        self.Minv_upper = pin.computeMinverse(model, data, q)
        self.g = pin.computeGeneralizedGravity(model, data, q)
        self.nle = pin.nonLinearEffects(model, data, q, v)
        tip = data.oMf[self.tip_id]
        self.tip_pos = tip.translation
        self.tip_rot = tip.rotation
        self.elbow_height = float(data.oMf[self.elbow_id].translation[2])
        self.J_elbow_z = pin.getFrameJacobian(model, data, self.elbow_id, LWA)[2]

    def full_terms(self) -> None:
        """Fill ``Minv`` (symmetric), ``c`` = C q_dot and ordered ``H`` from the last :meth:`update`."""
        self.Minv[:] = self.Minv_upper
        self.Minv[self._il] = self.Minv.T[self._il]
        np.subtract(self.nle, self.g, out=self.c)
        _hessian_from_binding(self.H_raw, self.H)

    # -- quantities used by tests and tools, not by the hot loop ---------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), 7x7 (kg m^2), full symmetric."""
        M = pin.crba(self.model, self.data, q).copy()
        M[self._il] = M.T[self._il]
        return M

    def world_jacobian(self, q: np.ndarray) -> np.ndarray:
        """WORLD-frame Jacobian of the flange joint (6x7)."""
        pin.computeJointJacobians(self.model, self.data, q)
        return pin.getJointJacobian(self.model, self.data, self.flange_joint_id, WORLD).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q) in N m."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def coriolis_times_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, q_dot) q_dot in N m."""
        return pin.nonLinearEffects(self.model, self.data, q, v).copy() - self.gravity(q)

    def tip_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Tool-tip Jacobian (6x7, LOCAL_WORLD_ALIGNED)."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.tip_id, LWA).copy()

    def tip_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool-tip position (m) and rotation matrix in the world frame."""
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf[self.tip_id]
        return oMf.translation.copy(), oMf.rotation.copy()
