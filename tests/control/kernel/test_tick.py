"""The compiled tick's derived terms and its bound hot path, checked against Pinocchio and numpy."""

from __future__ import annotations

import copy
import inspect
import itertools
import pickle
import re

import numpy as np
import pinocchio as pin
import pytest

from coadapt_study.control.dynamics import RobotDynamics
from coadapt_study.control.impedance import OperationalSpaceImpedance
from coadapt_study.control.impedance_reference import NumpyOperationalSpaceImpedance
from coadapt_study.control.kernel import layouts as kl
from coadapt_study.control.kernel import tick as kn


def _random_states(dyn, n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(dyn.q_lower, dyn.q_upper), rng.normal(scale=0.8, size=7)


def test_tip_pose_jacobian_and_jdot_equal_pinocchios_frame_routines(loop, protocol):
    """The kernel derives them from crba's joint placements and WORLD Jacobian (Lie brackets for J_dot)."""
    dyn = loop.dynamics
    ctl = OperationalSpaceImpedance(dyn, protocol.controller, protocol.robot.torque_limits_nm)
    loop.reset(3)
    sample = loop.trajectory.sample(1.0)
    for q, v in _random_states(dyn, 30, seed=3):
        ctl.torque(q, v, sample)
        tip, J, dJv = ctl.tip_pos.copy(), ctl.J_tip.copy(), ctl.dJv.copy()
        dyn.update(q, v)  # Pinocchio's frame routines: getFrameJacobian(TimeVariation), oMf
        assert np.allclose(tip, dyn.tip_pos, atol=1e-12)
        assert np.allclose(J, dyn.J, atol=1e-12)
        assert np.allclose(dJv, dyn.dJ @ v, rtol=1e-10, atol=1e-10)


def _with_null_space(protocol, **gains):
    ns = protocol.controller.null_space
    return protocol.controller.model_copy(update={"null_space": ns.model_copy(update=gains)})


@pytest.mark.parametrize(
    "gains",
    [
        {"k3": 200.0},  # manipulability gradient (Lie-bracket Hessian, suffix sums) dominates tau_nl
        {"k5": 400.0, "elbow_min_height_m": 2.0},  # the elbow is always "too low": the k5 term acts
    ],
    ids=["manipulability", "elbow"],
)
def test_null_space_torque_equals_the_one_from_pinocchios_routines(loop, protocol, gains):
    """tau_nl is compared as a 7-vector, before the projector N_p (which removes any J^T y and so
    would hide most directions of an error); the numpy reference uses Pinocchio's kinematic Hessian
    and frame Jacobians."""
    dyn = loop.dynamics
    limits = protocol.robot.torque_limits_nm
    cfg = _with_null_space(protocol, **gains)
    fast, ref = OperationalSpaceImpedance(dyn, cfg, limits), NumpyOperationalSpaceImpedance(dyn, cfg, limits)
    fast_off = OperationalSpaceImpedance(dyn, _with_null_space(protocol, k3=0.0, k5=0.0), limits)
    loop.reset(1)
    sample = loop.trajectory.sample(0.5)
    for q, v in _random_states(dyn, 20, seed=11):
        fast.torque(q, v, sample)
        tau_nl, raw = fast.tau_nl.copy(), fast.tau_raw.copy()
        fast_off.torque(q, v, sample)
        ref.torque(q, v, sample)
        assert np.abs(tau_nl - fast_off.tau_nl).max() > 1e-2  # the term is really there
        assert np.allclose(tau_nl, ref.tau_nl, rtol=1e-10, atol=1e-10)
        assert np.allclose(raw, ref.tau_raw, rtol=1e-9, atol=1e-8)


def test_arbitrary_tip_and_elbow_frame_placements(loop, protocol):
    """Frames with random placements (rotation included) on other joints: the kernel's oMi * placement,
    Jacobian shift and elbow column count must match Pinocchio's frame routines."""
    rng = np.random.default_rng(5)
    dyn = RobotDynamics(loop.plant.description)
    model = dyn.model

    def placement() -> pin.SE3:
        return pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.1, size=3))

    tip = model.addFrame(pin.Frame("test_tip", dyn.flange_joint_id, placement(), pin.FrameType.OP_FRAME))
    elbow = model.addFrame(pin.Frame("test_elbow", 3, placement(), pin.FrameType.OP_FRAME))
    dyn.data = model.createData()
    dyn.tip_id, dyn.elbow_id = tip, elbow
    cfg = _with_null_space(protocol, k5=400.0, elbow_min_height_m=2.0)
    limits = protocol.robot.torque_limits_nm
    fast, ref = OperationalSpaceImpedance(dyn, cfg, limits), NumpyOperationalSpaceImpedance(dyn, cfg, limits)
    assert fast.cfg_vec[kn.C_PARAMS + kn.P_ELBOW_NV] == 3
    loop.reset(2)
    for q, v in _random_states(dyn, 20, seed=2):
        sample = loop.trajectory.sample(rng.uniform(0.0, 5.0))
        a = fast.torque(q, v, sample)
        e, tau_nl, tip_pos = fast.e.copy(), fast.tau_nl.copy(), fast.tip_pos.copy()
        b = ref.torque(q, v, sample)
        assert np.allclose(tip_pos, dyn.tip_pos, atol=1e-12)
        assert np.allclose(e, ref.e, atol=1e-10)  # orientation error: the tip rotation is used right
        assert np.allclose(tau_nl, ref.tau_nl, rtol=1e-10, atol=1e-10)
        assert np.allclose(a.F_tsk, b.F_tsk, rtol=1e-9, atol=1e-8)


def test_a_controller_refuses_to_be_pickled_or_copied(loop, protocol):
    ctl = OperationalSpaceImpedance(loop.dynamics, protocol.controller, protocol.robot.torque_limits_nm)
    with pytest.raises(TypeError, match="raw addresses"):
        pickle.dumps(ctl)
    with pytest.raises(TypeError, match="raw addresses"):
        copy.deepcopy(ctl)


def test_bound_hot_path_equals_the_general_call_and_writes_mujocos_torque(protocol):
    from coadapt_study.loop import ControlLoop

    loop = ControlLoop(protocol)
    loop.reset(2)
    F = np.array([3.0, -2.0, -40.0, 0.1, 0.0, -0.2])
    loop.set_command(F, stiffness_xyz=(2500.0, 2500.0, 90.0))
    loop.substeps(700)
    plant, ctl = loop.plant, loop.controller
    q, v, t = plant.q.copy(), plant.qd.copy(), loop.t
    ctl.tick(t)
    tau_bound, ref_bound = ctl.tau.copy(), ctl.reference.packed.copy()
    assert np.array_equal(plant.data.qfrc_applied[:7], tau_bound)
    expected_ref = loop.trajectory.sample(t)
    assert np.array_equal(ref_bound, expected_ref.packed)
    assert expected_ref.force_n > 0.0
    res = ctl.torque(q, v, expected_ref, F)
    assert np.allclose(res.tau, tau_bound, rtol=1e-12, atol=1e-12)
    assert res.F_cmd[2] == pytest.approx(res.F_tsk[2] + F[2])


def test_binding_a_strided_array_is_refused_with_its_name(loop, protocol):
    ctl = OperationalSpaceImpedance(loop.dynamics, protocol.controller, protocol.robot.torque_limits_nm)
    strided = np.zeros(14)[::2]
    with pytest.raises(ValueError, match="q: expected a contiguous float64 array of shape"):
        ctl.bind(strided, np.zeros(7), np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match="F_ext"):
        ctl.bind(np.zeros(7), np.zeros(7), np.zeros(6, dtype=np.float32), np.zeros(7))


def test_cholesky_helpers_solve_and_give_the_determinant():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(6, 9))
    A = X @ X.T + 0.1 * np.eye(6)
    L = np.zeros((6, 6))
    assert kn.cholesky_inplace(A, L)
    b = rng.normal(size=6)
    x = np.zeros(6)
    kn.cholesky_solve(L, b, x)
    assert np.allclose(x, np.linalg.solve(A, b), rtol=1e-12)
    assert np.prod(np.diag(L)) ** -2 == pytest.approx(np.linalg.det(A), rel=1e-10)
    assert not kn.cholesky_inplace(-A, L)


def test_setting_a_gain_after_construction_reaches_the_kernel(loop, protocol):
    """The gains live only in the packed vector the kernel reads: ``ctl.k3 = ...`` gives the torque of a
    controller built with that k3, in the kernel and in the numpy reference alike."""
    dyn = loop.dynamics
    limits = protocol.robot.torque_limits_nm
    built = OperationalSpaceImpedance(dyn, _with_null_space(protocol, k3=200.0), limits)
    changed = OperationalSpaceImpedance(dyn, protocol.controller, limits)
    ref = NumpyOperationalSpaceImpedance(dyn, protocol.controller, limits)
    loop.reset(1)
    sample = loop.trajectory.sample(0.5)
    q, v = next(_random_states(dyn, 1, seed=4))
    before = changed.torque(q, v, sample).tau.copy()
    changed.k3 = 200.0
    ref.k3 = 200.0
    assert changed.cfg_vec[kn.C_PARAMS + kn.P_K3] == 200.0
    after = changed.torque(q, v, sample).tau.copy()
    assert np.abs(after - before).max() > 1e-3  # the kernel's torque changed
    assert np.array_equal(after, built.torque(q, v, sample).tau)
    assert np.allclose(ref.torque(q, v, sample).tau, after, rtol=1e-9, atol=1e-8)


def test_torque_limits_and_their_weights_have_one_home(loop, protocol):
    ctl = OperationalSpaceImpedance(loop.dynamics, protocol.controller, protocol.robot.torque_limits_nm)
    assert np.array_equal(ctl.tau_max, ctl.cfg_vec[kn.C_TAUMAX : kn.C_TAUMAX + 7])
    ctl.tau_max = np.full(7, 10.0)
    assert np.array_equal(ctl.cfg_vec[kn.C_TAUMAX : kn.C_TAUMAX + 7], np.full(7, 10.0))
    assert np.allclose(ctl.W, 0.01) and np.array_equal(ctl.W, ctl.cfg_vec[kn.C_W : kn.C_W + 7])
    with pytest.raises(ValueError, match="read-only"):
        ctl.W[0] = 1.0  # derived from tau_max: not settable on its own
    with pytest.raises(ValueError, match="7 entries"):
        ctl.tau_max = np.ones(6)
    loop.reset(1)
    tau = ctl.torque(
        loop.plant.q, np.zeros(7), loop.trajectory.sample(0.0), np.array([0, 0, -500.0, 0, 0, 0])
    )
    assert np.abs(tau.tau).max() <= 10.0 + 1e-12  # the kernel saturates at the new limits


def test_workspace_regions_are_consecutive_disjoint_and_fill_the_workspace():
    names = [name for name, _ in kl.WORKSPACE]
    spans = sorted(
        (kl.WORKSPACE_OFFSETS[name], kl.WORKSPACE_OFFSETS[name] + size) for name, size in kl.WORKSPACE
    )
    assert spans[0][0] == 0
    for (_, end), (start, _) in itertools.pairwise(spans):
        assert start == end  # no overlap and no gap
    assert spans[-1][1] == kl.N_WS == sum(size for _, size in kl.WORKSPACE)
    for name in names:  # the module constants the kernel reads are the generated offsets
        assert getattr(kn, name) == kl.WORKSPACE_OFFSETS[name]


def test_the_kernel_slices_each_workspace_region_with_its_listed_size():
    source = inspect.getsource(kn)
    sliced = re.findall(r"ws\[(W_\w+) : (W_\w+) \+ (\d+)\]", source)
    assert sliced, "no workspace slices found in the kernel source"
    sizes = dict(kl.WORKSPACE)
    for start, again, size in sliced:
        assert start == again
        assert int(size) == sizes[start], f"{start}: sliced with {size}, listed with {sizes[start]}"
    assert {start for start, _, _ in sliced} == set(sizes)  # every listed region is used


def test_layout_refuses_repeated_names_and_empty_regions():
    assert kl.layout((("a", 2), ("b", 3))) == ({"a": 0, "b": 2}, 5)
    with pytest.raises(ValueError, match="listed twice"):
        kl.layout((("a", 2), ("a", 3)))
    with pytest.raises(ValueError, match="size 0"):
        kl.layout((("a", 0),))
