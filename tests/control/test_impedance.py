"""The operational-space impedance controller (eqs. 1-7) in closed loop with MuJoCo."""

from __future__ import annotations

import numpy as np
import pytest

from coadapt_study.control.impedance import OperationalSpaceImpedance, critical_damping
from coadapt_study.control.impedance_reference import NumpyOperationalSpaceImpedance
from coadapt_study.errors import SimulationDivergedError
from coadapt_study.loop import ControlLoop

#: Free-space tests track a reference this far above the surface (reachable; the task's own z reference,
#: 0.44 m up in the paper's regime, is only the anchor of the z spring and out of reach in free space).
FREE_SPACE_OFFSET_M = 0.25


def test_compiled_kernel_equals_the_numpy_reference(loop, protocol):
    dyn = loop.dynamics
    fast = OperationalSpaceImpedance(dyn, protocol.controller, protocol.robot.torque_limits_nm)
    ref_ctl = NumpyOperationalSpaceImpedance(dyn, protocol.controller, protocol.robot.torque_limits_nm)
    loop.reset(3)
    rng = np.random.default_rng(7)
    for _ in range(40):
        q = rng.uniform(dyn.q_lower, dyn.q_upper)
        v = rng.normal(scale=0.5, size=7)
        sample = loop.trajectory.sample(rng.uniform(0.0, 5.0))
        F = rng.normal(scale=30.0, size=6)
        kz = rng.uniform(50, 150)
        fast.set_stiffness(2500, 2500, kz)
        ref_ctl.set_stiffness(2500, 2500, kz)
        a = fast.torque(q, v, sample, F)
        raw_fast = fast.tau_raw.copy()
        b = ref_ctl.torque(q, v, sample, F)
        assert np.allclose(raw_fast, ref_ctl.tau_raw, rtol=1e-9, atol=1e-8)
        assert np.allclose(a.F_tsk, b.F_tsk, rtol=1e-9, atol=1e-8)
        assert a.n_saturated == b.n_saturated
        assert a.manipulability == pytest.approx(b.manipulability, rel=1e-9)
        assert a.singular_damping == pytest.approx(b.singular_damping, rel=1e-9, abs=1e-15)


def test_critical_damping_formula():
    assert np.allclose(critical_damping(np.array([100.0, 2500.0])), [20.0, 100.0])
    assert np.allclose(critical_damping(np.array([100.0]), 0.5), [10.0])


def test_gravity_compensation_holds_a_pose_for_5_s(loop):
    loop.reset(1, z_offset_m=FREE_SPACE_OFFSET_M, in_air=True)
    plant, dyn = loop.plant, loop.dynamics
    x0 = plant.state().tip_pos
    for _ in range(5000):
        plant.step(dyn.gravity(plant.q))
    drift = np.linalg.norm(plant.state().tip_pos - x0)
    assert drift < 1e-3, f"drift {drift * 1000:.3f} mm"


@pytest.mark.parametrize("task", [2, 3])
def test_free_space_tracking_at_high_stiffness(protocol, task):
    loop = ControlLoop(protocol)
    loop.reset(task, z_offset_m=FREE_SPACE_OFFSET_M, in_air=True)
    loop.set_command(stiffness_xyz=(2500.0, 2500.0, 2500.0))
    traj, plant = loop.trajectory, loop.plant
    n = int(protocol.tasks.get(task).duration_s / loop.dt)
    err = np.empty(n)
    for k in range(n):
        loop.substeps(1)
        err[k] = np.linalg.norm(traj.sample(loop.t).pos - plant.data.site_xpos[plant.tip_site])
    assert not plant.state().contact
    rms_mm = 1000 * float(np.sqrt(np.mean(err**2)))
    assert rms_mm < 5.0, f"RMS {rms_mm:.3f} mm"


@pytest.mark.parametrize("press_n", [220.0, 260.0])  # in contact: above the ~195 N pull of k_z 100
def test_contact_force_settles_to_the_static_expectation(protocol, press_n):
    loop = ControlLoop(protocol)
    loop.reset(1)
    F = np.zeros(6)
    F[2] = -press_n
    loop.set_command(F, stiffness_xyz=(2500.0, 2500.0, 100.0))
    loop.substeps(3000)
    plant, ctl = loop.plant, loop.controller
    state = plant.state()
    Lam = ctl.operational_inertia(state.q)
    stiffness_term = float((Lam @ (ctl.Kp * ctl.e))[2])  # the z force the K_p e term asks for, N (+z up)
    expected = press_n - stiffness_term
    assert state.contact
    assert abs(state.contact_force_n - expected) <= 0.03 * expected, (state.contact_force_n, expected)
    # the F/T sensor (weight-compensated) reads the same normal force
    assert abs(state.wrench[2] - state.contact_force_n) <= 0.03 * expected


def test_null_space_torque_moves_the_elbow_not_the_tool(protocol):
    loop = ControlLoop(protocol)
    loop.reset(1, z_offset_m=FREE_SPACE_OFFSET_M, in_air=True)
    loop.set_command(stiffness_xyz=(2500.0, 2500.0, 2500.0))
    loop.substeps(500)
    plant, ctl = loop.plant, loop.controller
    tip0 = plant.data.site_xpos[plant.tip_site].copy()
    q0 = plant.q.copy()
    # a joint-space push on the shoulder/elbow joints, projected by N_p (eq. 6)
    ctl.tau_nl_extra[:] = [0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 0.0]
    max_dev = 0.0
    for _ in range(20):
        loop.substeps(100)
        max_dev = max(max_dev, float(np.linalg.norm(plant.data.site_xpos[plant.tip_site] - tip0)))
    ctl.tau_nl_extra[:] = 0.0
    posture_change = float(np.abs(plant.q - q0).max())
    assert posture_change > 0.05, f"posture moved only {posture_change:.4f} rad"
    assert max_dev < 1e-3, f"tool moved {max_dev * 1000:.3f} mm"


def test_near_singular_posture_gives_finite_damped_torques(loop, protocol):
    ctl = OperationalSpaceImpedance(loop.dynamics, protocol.controller, protocol.robot.torque_limits_nm)
    loop.reset(1)
    q = np.array([0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0])  # arm stretched straight up
    res = ctl.torque(q, np.zeros(7), loop.trajectory.sample(0.0), np.zeros(6))
    assert np.all(np.isfinite(res.tau))
    assert res.singular_damping > 0.0
    assert res.manipulability < protocol.controller.manipulability_threshold


def test_runaway_joint_speed_raises_a_specific_error(loop, protocol):
    ctl = OperationalSpaceImpedance(loop.dynamics, protocol.controller, protocol.robot.torque_limits_nm)
    loop.reset(1)
    with pytest.raises(SimulationDivergedError, match="rad/s"):
        ctl.torque(loop.plant.q.copy(), np.full(7, 50.0), loop.trajectory.sample(0.0))
    with pytest.raises(SimulationDivergedError):
        ctl.torque(np.full(7, np.nan), np.zeros(7), loop.trajectory.sample(0.0))
