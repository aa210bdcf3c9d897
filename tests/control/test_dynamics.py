"""Pinocchio's model and MuJoCo's agree on the Panda with its tool."""

from __future__ import annotations

import mujoco
import numpy as np

from coadapt_study.sim.scene import TIP_SITE

TOL = 1e-8


def _mujoco_terms(plant, q, v):
    m = plant.model
    d = mujoco.MjData(m)
    d.qpos[:] = q
    d.qvel[:] = v
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    bias = d.qfrc_bias.copy()
    d0 = mujoco.MjData(m)
    d0.qpos[:] = q
    mujoco.mj_forward(m, d0)
    g = d0.qfrc_bias.copy()
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jp, jr, sid)
    return M, g, bias - g, np.vstack([jp, jr]), d.site_xpos[sid].copy()


def test_mass_gravity_coriolis_and_jacobian_agree_at_50_random_states(loop):
    dyn, plant = loop.dynamics, loop.plant
    rng = np.random.default_rng(12345)
    worst = dict(M=0.0, g=0.0, c=0.0, J=0.0, x=0.0)
    for _ in range(50):
        q = rng.uniform(dyn.q_lower, dyn.q_upper)
        v = rng.normal(scale=1.5, size=7)
        M, g, c, J, x = _mujoco_terms(plant, q, v)
        worst["M"] = max(worst["M"], np.abs(M - dyn.mass_matrix(q)).max())
        worst["g"] = max(worst["g"], np.abs(g - dyn.gravity(q)).max())
        worst["c"] = max(worst["c"], np.abs(c - dyn.coriolis_times_velocity(q, v)).max())
        worst["J"] = max(worst["J"], np.abs(J - dyn.tip_jacobian(q)).max())
        worst["x"] = max(worst["x"], np.abs(x - dyn.tip_pose(q)[0]).max())
    assert all(v <= TOL for v in worst.values()), worst


def test_models_share_the_tool_mass_and_have_no_fingers(loop):
    m = loop.plant.model
    names = [m.body(i).name for i in range(m.nbody)]
    assert not any("finger" in n or "hand" in n for n in names)
    pin_mass = sum(inertia.mass for inertia in loop.dynamics.model.inertias)
    assert abs(pin_mass - float(m.body_mass.sum())) < 1e-12
    assert m.nv == 7 and loop.dynamics.model.nv == 7


def test_kinematic_hessian_matches_finite_differences(loop):
    dyn = loop.dynamics
    q = np.random.default_rng(3).uniform(dyn.q_lower, dyn.q_upper)
    dyn.update(q, np.zeros(7))
    dyn.full_terms()
    H = dyn.H.copy()
    eps = 1e-6
    for k in range(7):
        dq = np.zeros(7)
        dq[k] = eps
        fd = (dyn.world_jacobian(q + dq) - dyn.world_jacobian(q - dq)) / (2 * eps)
        assert np.abs(fd - H[:, :, k]).max() < 1e-7
