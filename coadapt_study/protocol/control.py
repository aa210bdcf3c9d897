"""Protocol sections for the robot, the scene, the controller and the task references.

Units: lengths in m, angles in rad, forces in N, torques in N m, times in s. Controller stiffnesses are
the diagonal of ``K_p`` in eq. 2, which is pre-multiplied by the operational-space inertia Lambda, so
their unit is 1/s^2 (acceleration per metre of error); damping ``K_d`` is derived from them.

Every field here changes the physics a participant feels or the task PPO learns, so none has a default:
a protocol spells each one out.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from coadapt_study.protocol.base import Float, StrictModel

#: A gain or stiffness: positive and at most 1e5 (1/s^2 for K_p: far above what a 1 kHz loop holds).
Gain = Annotated[Float, Field(gt=0, le=1e5)]
#: A null-space gain of eq. 7: non-negative, at most 1e3.
NullGain = Annotated[Float, Field(ge=0, le=1e3)]
#: A horizontal coordinate within the Panda's reach (0.855 m from its base axis), m.
ReachCoordinate = Annotated[Float, Field(ge=-0.855, le=0.855)]

#: Franka Panda rated joint torques, N m (datasheet): the torque limits may be lowered, never raised.
PANDA_RATED_TORQUE_NM = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: Franka Panda joint position limits, rad (datasheet), lower and upper.
PANDA_JOINT_LOWER_RAD = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
PANDA_JOINT_UPPER_RAD = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)

#: The smallest physics step, s: below 0.1 ms MuJoCo gains no accuracy for this scene (its default is
#: 2 ms) and an episode costs tens of thousands of steps per second of task.
MIN_TIMESTEP_S = 1e-4
#: Joint vectors of the Panda: seven floats.
Joints = tuple[Float, Float, Float, Float, Float, Float, Float]


class ToolConfig(StrictModel):
    """The rigid tool on the flange: a cylindrical shaft with a spherical tip (m, kg)."""

    mass_kg: Annotated[Float, Field(gt=0, le=3.0)] = Field(
        description="tool mass, kg (at most the Panda's 3 kg payload)"
    )
    length_m: Annotated[Float, Field(gt=0.02, le=0.5)] = Field(description="flange to tip centre, m")
    shaft_radius_m: Annotated[Float, Field(gt=0, le=0.05)] = Field(description="shaft radius, m")
    tip_radius_m: Annotated[Float, Field(gt=0.002, le=0.05)] = Field(
        description="radius of the spherical tip (the only part that touches the surface), m"
    )


class RobotConfig(StrictModel):
    """The arm: example-robot-data's Franka Panda with the tool."""

    description: Literal["example-robot-data/panda"] = Field(
        description="robot description, read from the installed example-robot-data package"
    )
    torque_limits_nm: Joints = Field(
        description="joint torque limits, N m, joints 1-7; at most the Panda's rated torques "
        "(87, 87, 87, 87, 12, 12, 12)"
    )
    tool: ToolConfig = Field(description="the tool on the flange")
    posture_rad: Joints = Field(
        description="seed posture of the inverse kinematics that places the tool at a task's start, rad, "
        "joints 1-7, within the Panda's joint limits"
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
HalfSize = Annotated[Float, Field(gt=0, le=1.0)]


class SurfaceConfig(StrictModel):
    """The work surface: a thick table top. Contact uses MuJoCo's direct stiffness/damping solref.

    ``stiffness`` (N/m per unit constraint mass) and ``damping`` (N s/m per unit mass) become
    ``solref = (-stiffness, -damping)``; ``solimp`` sets the impedance's width (m).
    """

    height_m: Annotated[Float, Field(gt=0.0, lt=1.0)] = Field(description="height of the top surface, m")
    center_xy_m: tuple[ReachCoordinate, ReachCoordinate] = Field(
        description="x, y of the table's centre, m (within the Panda's 0.855 m reach)"
    )
    half_size_m: tuple[HalfSize, HalfSize, HalfSize] = Field(description="half sizes x, y, z of the table, m")
    stiffness: Annotated[Float, Field(gt=0, le=1e6)] = Field(
        description="contact stiffness, N/m per unit constraint mass (MuJoCo solref = -stiffness)"
    )
    damping: Annotated[Float, Field(ge=0, le=1e4)] = Field(
        description="contact damping, N s/m per unit constraint mass (MuJoCo solref = -damping)"
    )
    friction: Annotated[Float, Field(ge=0, le=2)] = Field(
        description="sliding friction coefficient between tip and surface (dimensionless)"
    )
    solimp: tuple[Float, Float, Float] = Field(
        description="MuJoCo solimp (dmin, dmax, width): 0 < dmin <= dmax < 1, 0 < width <= 0.1 m"
    )

    @field_validator("solimp")
    @classmethod
    def _valid_solimp(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        dmin, dmax, width = v
        if not (0 < dmin <= dmax < 1 and 0 < width <= 0.1):
            raise ValueError(f"solimp needs 0 < dmin <= dmax < 1 and 0 < width <= 0.1 m, got {v}")
        return v


class SceneConfig(StrictModel):
    """Physics settings and the scene's objects."""

    timestep_s: Annotated[Float, Field(ge=MIN_TIMESTEP_S, le=0.01)] = Field(
        description="physics step = control tick, s (0.1 ms to 10 ms; 1 ms is 1 kHz control)"
    )
    integrator: Literal["implicitfast", "Euler", "RK4", "implicit"] = Field(description="MuJoCo integrator")
    surface: SurfaceConfig = Field(description="the work surface")
    marker_radius_m: Annotated[Float, Field(gt=0, le=0.1)] = Field(
        description="radius of the red contact marker the participant sees, m"
    )


class AxisStiffness(StrictModel):
    """Diagonal of K_p in eq. 2 (1/s^2): translational x, y, z and rotational."""

    x: Gain = Field(description="K_p along x, 1/s^2 (Task 3: set by the agent)")
    y: Gain = Field(description="K_p along y, 1/s^2 (Task 3: set by the agent)")
    z: Gain = Field(description="K_p along z, 1/s^2 (the agent sets it in every task)")
    rotation: Gain = Field(description="rotational K_p, 1/s^2")


class NullSpaceGains(StrictModel):
    """Gains of eq. 7. ``k1``: task-torque minimisation, ``k2``: joint-velocity damping (1/s),
    ``k3``: manipulability gradient, ``k4``: joint-limit gradient, ``k5``: elbow-up term.
    ``elbow_min_height_m``: the elbow (link 4 origin) is pushed up when below this height."""

    k1: NullGain = Field(description="eq. 7 task-torque minimisation gain")
    k2: NullGain = Field(description="eq. 7 joint-velocity damping gain, 1/s")
    k3: NullGain = Field(description="eq. 7 manipulability-gradient gain")
    k4: NullGain = Field(description="eq. 7 joint-limit-gradient gain")
    k5: NullGain = Field(description="eq. 7 elbow-up gain")
    elbow_min_height_m: Annotated[Float, Field(ge=0, le=1.5)] = Field(
        description="the elbow (link 4 origin) is pushed up when below this height, m"
    )


class ControllerConfig(StrictModel):
    """The operational-space impedance controller (eqs. 1-7)."""

    stiffness: AxisStiffness = Field(description="diagonal of K_p in eq. 2, 1/s^2")
    damping_ratio: Annotated[Float, Field(gt=0, le=10)] = Field(
        description="zeta of K_d = 2 zeta sqrt(K_p) (1 = critical damping)"
    )
    null_space: NullSpaceGains = Field(description="gains of eq. 7")
    manipulability_threshold: Annotated[Float, Field(gt=0, le=1)] = Field(
        description="below this manipulability sqrt(det(J J^T)) the operational-space inertia is damped"
    )
    max_damping: Annotated[Float, Field(gt=0, le=1)] = Field(
        description="largest damping added to the inertia near a singularity (dimensionless)"
    )
    max_position_error_m: Annotated[Float, Field(gt=0, le=1.0)] = Field(
        description="the position error is bounded to this norm before use, m"
    )
    max_orientation_error_rad: Annotated[Float, Field(gt=0, le=3.1416)] = Field(
        description="the orientation error is bounded to this norm before use, rad"
    )
    divergence_joint_speed_rad_s: Annotated[Float, Field(gt=0, le=100)] = Field(
        description="a joint faster than this (or a non-finite state) ends the episode as diverged, rad/s"
    )


#: The motions a task's reference can follow.
TaskKind = Literal["static", "line_y", "circle"]


class TaskReference(StrictModel):
    """A task's reference: start point on the surface, motion, z offset and contact force.

    ``kind``: ``static`` (Task 1), ``line_y`` (Task 2: back and forth along y with ``amplitude_m``
    and ``period_s``), ``circle`` (Task 3: a circle of radius ``amplitude_m`` in x-y). A moving task
    needs ``amplitude_m`` and ``period_s``; a static one has neither (it does not move).
    The z reference is ``z_offset_m`` above the surface (a positive offset makes the z stiffness pull
    the tool up, so force must be added to hold contact). Motions and the reference force start
    smoothly over ``ramp_s`` and the reference force over ``force_ramp_s`` (quintic blends), so no step
    reaches the controller.
    """

    kind: TaskKind = Field(description="static (Task 1), line_y (Task 2) or circle (Task 3)")
    duration_s: Annotated[Float, Field(gt=0, le=120)] = Field(description="episode length, s")
    reference_force_n: Annotated[Float, Field(gt=0, le=500)] = Field(
        description="the contact force to hold, N (the success criterion's reference)"
    )
    start_xy_m: tuple[ReachCoordinate, ReachCoordinate] = Field(
        description="x, y of the start point on the surface, m"
    )
    #: Up to 1 m: the z reference is only the anchor of the z spring (never reached in contact), so the cap
    #: is a sanity bound, not a workspace limit; the force it gives is bounded by ``max_position_error_m``.
    z_offset_m: Annotated[Float, Field(ge=0, le=1.0)] = Field(
        description="height of the z reference above the touching height, m (the z spring's anchor)"
    )
    amplitude_m: Annotated[Float, Field(gt=0, le=0.3)] | None = Field(
        default=None,
        description="moving tasks only: half-travel of line_y or radius of circle, m (absent when static)",
    )
    period_s: Annotated[Float, Field(ge=0.5, le=600)] | None = Field(
        default=None, description="moving tasks only: period of the motion, s (absent when static)"
    )
    ramp_s: Annotated[Float, Field(ge=0, le=60)] = Field(
        description="the motion starts smoothly over this time, s"
    )
    force_ramp_s: Annotated[Float, Field(ge=0, le=60)] = Field(
        description="the reference force rises smoothly over this time, s"
    )

    @model_validator(mode="after")
    def _motion_has_amplitude(self) -> TaskReference:
        moving = self.kind != "static"
        for name in ("amplitude_m", "period_s"):
            given = getattr(self, name) is not None
            if moving and not given:
                raise ValueError(f"{name} is required for a '{self.kind}' task")
            if not moving and given:
                raise ValueError(f"{name}: a 'static' task does not move; remove it")
        if self.ramp_s >= self.duration_s or self.force_ramp_s >= self.duration_s:
            raise ValueError(
                f"ramp_s ({self.ramp_s}) and force_ramp_s ({self.force_ramp_s}) must be shorter than "
                f"duration_s ({self.duration_s})"
            )
        return self

    @property
    def motion_amplitude_m(self) -> float:
        """The motion's amplitude, m (0 for a static task)."""
        return 0.0 if self.amplitude_m is None else self.amplitude_m

    @property
    def motion_period_s(self) -> float:
        """The motion's period, s (any positive value for a static task, which does not move)."""
        return 1.0 if self.period_s is None else self.period_s


class TasksConfig(StrictModel):
    """The three tasks of the study, by number."""

    task1: TaskReference = Field(description="Task 1's reference (static contact force)")
    task2: TaskReference = Field(description="Task 2's reference (back and forth along y)")
    task3: TaskReference = Field(description="Task 3's reference (a circle in x-y)")

    def get(self, task: int) -> TaskReference:
        """The reference of task 1, 2 or 3."""
        if task not in (1, 2, 3):
            raise ValueError(f"task must be 1, 2 or 3, got {task!r}")
        return getattr(self, f"task{task}")
