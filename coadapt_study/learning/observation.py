"""The agent's observation: the paper's state vector, scaled and laid out in one table.

| index (Tasks 1-2) | content | unit before scaling | divisor |
|---|---|---|---|
| 0-2   | tool-tip position minus the task's start point (x, y, z) | m | ``position_m`` |
| 3-6   | tool orientation, unit quaternion (w, x, y, z), sign fixed so x >= 0 | - | 1 |
| 7-9   | tool linear velocity | m/s | ``linear_velocity_m_s`` |
| 10-12 | tool angular velocity | rad/s | ``angular_velocity_rad_s`` |
| 13-19 | estimated joint torques (the applied torques, 7 joints) | N m | the joint's limit |
| 20-22 | contact force on the tool (F/T sensor, weight-compensated, world axes) | N | ``force_n`` |
| 23-25 | contact torque about the sensor | N m | ``torque_nm`` |
| 26-28 | reference position minus the start point | m | ``position_m`` |
| 29    | reference contact force F_ref | N | ``force_n`` |
| 30    | episode phase t / T (progress along the reference) | - | 1 |
| 31-32 | previous action z^-1: the superposed command after the lag (or the AI's own) | - | 1 |

That is 33 entries, the paper's count, for Tasks 1-2. In Task 3 the previous action has six entries
(31-36), so the observation has 37: the paper states 33 for all tasks, which cannot hold when z^-1
carries all six actions; we keep all six rather than drop some. Every entry is clipped to
``[-clip, clip]``. At an episode start the previous action is 0 (mid-range).

The vector is filled per tick by :class:`~coadapt_study.learning.observation_builder.ObservationBuilder`;
this module is the layout alone, which readers of recorded observations import without the simulator.
"""

from __future__ import annotations

BASE_DIM = 31  # everything before the previous action


def observation_dim(action_dim: int) -> int:
    """Length of the observation for an action of ``action_dim`` entries."""
    return BASE_DIM + action_dim
