"""Protocol sections for the robot, the scene, the controller and the task references.

Units: lengths in m, angles in rad, forces in N, torques in N m, times in s. Controller stiffnesses are
the diagonal of ``K_p`` in eq. 2, which is pre-multiplied by the operational-space inertia Lambda, so
their unit is 1/s^2 (acceleration per metre of error); damping ``K_d`` is derived from them.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from coadapt_study.protocol.base import StrictModel

#: A gain or stiffness: positive and at most 1e5 (1/s^2 for K_p: far above what a 1 kHz loop holds).
Gain = Annotated[float, Field(gt=0, le=1e5)]
#: A null-space gain of eq. 7: non-negative, at most 1e3.
NullGain = Annotated[float, Field(ge=0, le=1e3)]
#: A horizontal coordinate within the Panda's reach (0.855 m from its base axis), m.
ReachCoordinate = Annotated[float, Field(ge=-0.855, le=0.855)]

#: Franka Panda rated joint torques, N m (datasheet): the torque limits may be lowered, never raised.
PANDA_RATED_TORQUE_NM = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: Franka Panda joint position limits, rad (datasheet), lower and upper.
PANDA_JOINT_LOWER_RAD = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
PANDA_JOINT_UPPER_RAD = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)


class ToolConfig(StrictModel):
    """The rigid tool on the flange: a cylindrical shaft with a spherical tip (m, kg)."""

    mass_kg: Annotated[float, Field(gt=0, le=3.0)] = 0.5  # the Panda's payload is 3 kg
    length_m: Annotated[float, Field(gt=0.02, le=0.5)] = 0.2
    shaft_radius_m: Annotated[float, Field(gt=0, le=0.05)] = 0.015
    tip_radius_m: Annotated[float, Field(gt=0.002, le=0.05)] = 0.01


class RobotConfig(StrictModel):
    """The arm: example-robot-data's Franka Panda with the tool."""

    description: Literal["example-robot-data/panda"] = "example-robot-data/panda"
    torque_limits_nm: tuple[float, float, float, float, float, float, float] = (87, 87, 87, 87, 12, 12, 12)
    tool: ToolConfig = ToolConfig()
    #: Seed posture for the inverse kinematics that places the tool at a task's start (rad).
    posture_rad: tuple[float, float, float, float, float, float, float] = (
        0.0,
        -0.3,
        0.0,
        -2.2,
        0.0,
        1.9,
        0.785398,
    )

    @field_validator("torque_limits_nm")
    @classmethod
    def _positive_limits(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        for i, (t, rated) in enumerate(zip(v, PANDA_RATED_TORQUE_NM, strict=True)):
            if not 0 < t <= rated:
                raise ValueError(
                    f"joint {i + 1}: torque limit must be in (0, {rated:g}] N m (rated), got {t}"
                )
        return v

    @field_validator("posture_rad")
    @classmethod
    def _within_joint_limits(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        for i, (q, lo, hi) in enumerate(zip(v, PANDA_JOINT_LOWER_RAD, PANDA_JOINT_UPPER_RAD, strict=True)):
            if not lo <= q <= hi:
                raise ValueError(
                    f"joint {i + 1}: posture must be within the joint limits [{lo}, {hi}] rad, got {q}"
                )
        return v


#: A half size of the table top, m (at most 1 m).
HalfSize = Annotated[float, Field(gt=0, le=1.0)]


class SurfaceConfig(StrictModel):
    """The work surface: a thick table top. Contact uses MuJoCo's direct stiffness/damping solref.

    ``stiffness`` (N/m per unit constraint mass) and ``damping`` (N s/m per unit mass) become
    ``solref = (-stiffness, -damping)``; ``solimp`` sets the impedance's width (m).
    """

    height_m: Annotated[float, Field(gt=0.0, lt=1.0)] = 0.30
    center_xy_m: tuple[ReachCoordinate, ReachCoordinate] = (0.45, 0.0)
    half_size_m: tuple[HalfSize, HalfSize, HalfSize] = (0.35, 0.45, 0.05)
    stiffness: Annotated[float, Field(gt=0, le=1e6)] = 5000.0
    damping: Annotated[float, Field(ge=0, le=1e4)] = 150.0
    friction: Annotated[float, Field(ge=0, le=2)] = 0.05
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)

    @field_validator("solimp")
    @classmethod
    def _valid_solimp(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        dmin, dmax, width = v
        if not (0 < dmin <= dmax < 1 and 0 < width <= 0.1):
            raise ValueError(f"solimp needs 0 < dmin <= dmax < 1 and 0 < width <= 0.1 m, got {v}")
        return v


class SceneConfig(StrictModel):
    """Physics settings and the scene's objects."""

    timestep_s: Annotated[float, Field(gt=0, le=0.01)] = 0.001
    integrator: Literal["implicitfast", "Euler", "RK4", "implicit"] = "implicitfast"
    surface: SurfaceConfig = SurfaceConfig()
    marker_radius_m: Annotated[float, Field(gt=0, le=0.1)] = 0.012


class AxisStiffness(StrictModel):
    """Diagonal of K_p in eq. 2 (1/s^2): translational x, y, z and rotational."""

    x: Gain = 2500.0
    y: Gain = 2500.0
    z: Gain = 100.0
    rotation: Gain = 2500.0


class NullSpaceGains(StrictModel):
    """Gains of eq. 7. ``k1``: task-torque minimisation, ``k2``: joint-velocity damping (1/s),
    ``k3``: manipulability gradient, ``k4``: joint-limit gradient, ``k5``: elbow-up term.
    ``elbow_min_height_m``: the elbow (link 4 origin) is pushed up when below this height."""

    k1: NullGain = 0.5
    k2: NullGain = 2.0
    k3: NullGain = 2.0
    k4: NullGain = 2.0
    k5: NullGain = 20.0
    elbow_min_height_m: Annotated[float, Field(ge=0, le=1.5)] = 0.55


class ControllerConfig(StrictModel):
    """The operational-space impedance controller (eqs. 1-7)."""

    stiffness: AxisStiffness = AxisStiffness()
    damping_ratio: Annotated[float, Field(gt=0, le=10)] = 1.0
    null_space: NullSpaceGains = NullSpaceGains()
    #: Singularity handling: below this manipulability sqrt(det(J J^T)) Lambda is damped.
    manipulability_threshold: Annotated[float, Field(gt=0, le=1)] = 0.02
    max_damping: Annotated[float, Field(gt=0, le=1)] = 0.05
    #: The position and orientation errors are bounded to these norms (m, rad) before use.
    max_position_error_m: Annotated[float, Field(gt=0, le=1.0)] = 0.6
    max_orientation_error_rad: Annotated[float, Field(gt=0, le=3.1416)] = 0.5
    #: A joint speed above this (rad/s) or a non-finite state raises SimulationDivergedError.
    divergence_joint_speed_rad_s: Annotated[float, Field(gt=0, le=100)] = 20.0


class TaskReference(StrictModel):
    """A task's reference: start point on the surface, motion, z offset and contact force.

    ``kind``: ``static`` (Task 1), ``line_y`` (Task 2: back and forth along y with ``amplitude_m``
    and ``period_s``), ``circle`` (Task 3: a circle of radius ``amplitude_m`` in x-y).
    The z reference is ``z_offset_m`` above the surface (a positive offset makes the z stiffness pull
    the tool up, so force must be added to hold contact). Motions and the reference force start
    smoothly over ``ramp_s`` and the reference force over ``force_ramp_s`` (quintic blends), so no step
    reaches the controller.
    """

    kind: Literal["static", "line_y", "circle"]
    duration_s: Annotated[float, Field(gt=0, le=120)]
    reference_force_n: Annotated[float, Field(gt=0, le=500)]
    start_xy_m: tuple[ReachCoordinate, ReachCoordinate] = (0.45, 0.0)
    #: Up to 1 m: the z reference is only the anchor of the z spring (never reached in contact), so the cap
    #: is a sanity bound, not a workspace limit; the force it gives is bounded by ``max_position_error_m``.
    z_offset_m: Annotated[float, Field(ge=0, le=1.0)] = 0.4375
    amplitude_m: Annotated[float, Field(ge=0, le=0.3)] = 0.0
    period_s: Annotated[float, Field(ge=0.5, le=600)] = 4.0
    ramp_s: Annotated[float, Field(ge=0, le=60)] = 0.5
    force_ramp_s: Annotated[float, Field(ge=0, le=60)] = 0.2

    @model_validator(mode="after")
    def _motion_has_amplitude(self) -> TaskReference:
        if self.kind != "static" and self.amplitude_m <= 0:
            raise ValueError(f"amplitude_m must be > 0 for a '{self.kind}' task")
        if self.ramp_s >= self.duration_s or self.force_ramp_s >= self.duration_s:
            raise ValueError(
                f"ramp_s ({self.ramp_s}) and force_ramp_s ({self.force_ramp_s}) must be shorter than "
                f"duration_s ({self.duration_s})"
            )
        return self


def _default_tasks() -> dict[int, TaskReference]:
    return {
        1: TaskReference(kind="static", duration_s=4.0, reference_force_n=68.0),
        2: TaskReference(
            kind="line_y", duration_s=6.0, reference_force_n=68.0, amplitude_m=0.1, period_s=6.0
        ),
        3: TaskReference(
            kind="circle", duration_s=6.0, reference_force_n=68.0, amplitude_m=0.06, period_s=6.0
        ),
    }


class TasksConfig(StrictModel):
    """The three tasks of the study, by number."""

    task1: TaskReference = Field(default_factory=lambda: _default_tasks()[1])
    task2: TaskReference = Field(default_factory=lambda: _default_tasks()[2])
    task3: TaskReference = Field(default_factory=lambda: _default_tasks()[3])

    def get(self, task: int) -> TaskReference:
        """The reference of task 1, 2 or 3."""
        if task not in (1, 2, 3):
            raise ValueError(f"task must be 1, 2 or 3, got {task!r}")
        return getattr(self, f"task{task}")
