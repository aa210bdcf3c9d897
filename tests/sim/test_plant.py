"""The plant's read-outs: the weight-compensated F/T reading."""

from __future__ import annotations

import mujoco
import numpy as np


def _reference_wrench(plant) -> np.ndarray:
    """The reading as first written, with np.cross (the formula of Plant.sensor_wrench's docstring)."""
    d = plant.data
    R = d.site_xmat[plant.ft_site].reshape(3, 3)
    f_local = d.sensordata[plant._f_adr : plant._f_adr + 3]
    t_local = d.sensordata[plant._t_adr : plant._t_adr + 3]
    mg = plant._tool_mass * np.array(plant.model.opt.gravity)
    f_env = -(R @ f_local) - mg
    t_env = -(R @ t_local) - np.cross(R @ plant._tool_com_local, mg)
    return np.concatenate([f_env, t_env])


def test_sensor_wrench_is_the_cross_product_formula_bit_for_bit(loop):
    plant = loop.plant
    rng = np.random.default_rng(0)
    q0 = plant.q.copy()
    for _ in range(50):
        plant.data.qpos[: plant.nq] = q0 + rng.normal(0.0, 0.3, plant.nq)
        plant.data.qvel[: plant.nq] = rng.normal(0.0, 1.0, plant.nq)
        plant.data.qfrc_applied[: plant.nq] = rng.normal(0.0, 20.0, plant.nq)
        mujoco.mj_step(plant.model, plant.data)
        got, want = plant.sensor_wrench(), _reference_wrench(plant)
        assert np.array_equal(got, want), (got, want)
        assert np.abs(want[3:]).max() > 0.0  # the torque part is exercised
