"""ControlLoop: an episode's start, the reference it follows and the saturation it counts (LoopStats)."""

from __future__ import annotations

import numpy as np
import pytest

from coadapt_study.loop import ControlLoop, LoopStats

#: Free-space runs track a reference this far above the surface (reachable), m.
FREE_SPACE_OFFSET_M = 0.25


def test_reset_starts_an_episode_at_rest_at_t0_without_a_wrench(protocol):
    loop = ControlLoop(protocol)
    loop.reset(1)
    F = np.zeros(6)
    F[2] = -50.0
    loop.set_command(F)
    loop.substeps(10)
    assert loop.t == pytest.approx(10 * loop.dt) and loop.plant.qd.any()
    loop.reset(1)
    assert loop.t == 0.0 and loop.last is None and not loop.F_ext.any()
    assert np.array_equal(loop.plant.q, loop.start_posture(1)) and not loop.plant.qd.any()


def test_tracked_path_spans_the_reference(protocol):
    loop = ControlLoop(protocol)
    loop.reset(3, z_offset_m=FREE_SPACE_OFFSET_M, in_air=True)
    ys = []
    for _ in range(60):
        loop.substeps(100)
        ys.append(loop.plant.data.site_xpos[loop.plant.tip_site][1])
    assert np.ptp(ys) > 1.8 * protocol.tasks.task3.amplitude_m * 0.9


def test_torque_limits_are_never_exceeded_and_saturation_is_reported(protocol):
    loop = ControlLoop(protocol)
    loop.reset(1)
    F = np.zeros(6)
    F[2] = -2000.0  # far beyond what the Panda can press
    loop.set_command(F)
    stats = LoopStats()
    limits = np.array(protocol.robot.torque_limits_nm)
    plant = loop.plant
    for _ in range(200):
        res = loop.substeps(5, stats)
        assert np.all(np.abs(plant.data.qfrc_applied[:7]) <= limits + 1e-12)
        assert np.all(np.abs(res.tau) <= limits + 1e-12)
    assert stats.saturated_ticks > 0
    assert res.n_saturated == int(res.saturated.sum())
