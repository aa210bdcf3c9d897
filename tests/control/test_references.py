"""Task references: smooth starts and consistent derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from coadapt_study.control.references import TOOL_DOWN, TaskTrajectory


@pytest.mark.parametrize("task", [1, 2, 3])
def test_derivatives_match_finite_differences(protocol, task):
    traj = TaskTrajectory(protocol.tasks.get(task), touch_height_m=0.31)
    h = 1e-5
    for t in np.linspace(0.05, protocol.tasks.get(task).duration_s - 0.05, 37):
        p_m = traj.sample(t - h).pos.copy()
        v_m = traj.sample(t - h).vel.copy()
        p_p = traj.sample(t + h).pos.copy()
        v_p = traj.sample(t + h).vel.copy()
        s = traj.sample(t)
        assert np.allclose((p_p - p_m) / (2 * h), s.vel, atol=1e-6)
        assert np.allclose((v_p - v_m) / (2 * h), s.acc, atol=1e-4)
        assert np.array_equal(s.rot, TOOL_DOWN)  # the tool points down all along


@pytest.mark.parametrize("task", [1, 2, 3])
def test_motion_and_force_start_from_rest(protocol, task):
    traj = TaskTrajectory(protocol.tasks.get(task), touch_height_m=0.31)
    s = traj.sample(0.0)
    assert np.allclose(s.vel, 0.0) and np.allclose(s.acc, 0.0)
    assert s.force_n == 0.0
    late = traj.sample(protocol.tasks.get(task).force_ramp_s + 0.01)
    assert late.force_n == pytest.approx(protocol.tasks.get(task).reference_force_n)
    assert s.pos[2] == pytest.approx(0.31 + protocol.tasks.get(task).z_offset_m)


def test_task2_moves_along_y_only_and_task3_traces_a_circle(protocol):
    t2 = TaskTrajectory(protocol.tasks.task2, 0.31)
    pts2 = np.array([t2.sample(t).pos.copy() for t in np.linspace(0, 6, 300)])
    assert np.ptp(pts2[:, 0]) == 0.0 and np.ptp(pts2[:, 2]) == 0.0
    assert np.ptp(pts2[:, 1]) == pytest.approx(2 * protocol.tasks.task2.amplitude_m, rel=0.02)
    t3 = TaskTrajectory(protocol.tasks.task3, 0.31)
    a = protocol.tasks.task3.amplitude_m
    centre = np.array([t3.x0, t3.y0 + a])
    pts3 = np.array([t3.sample(t).pos[:2].copy() for t in np.linspace(0, 6, 300)])
    assert np.allclose(np.linalg.norm(pts3 - centre, axis=1), a, atol=1e-12)
