"""The top-level protocol: every number that defines a study, validated on load and frozen.

Every field that changes what a participant experiences or what PPO does is required: a protocol
file spells it out, and a missing one is an error naming it. Defaults remain only where a field changes
neither (each section's docstring says which, and why):

======================================  =====================================================
field (default)                         why a default is harmless
======================================  =====================================================
human.device.dualshock.vendor_id,       which pad is opened, not how it behaves
name_pattern, index
human.device.dualshock                  each rumble command is refreshed every agent tick,
.rumble_duration_ms (100)               so the felt intensity does not depend on it
human.display.render_scale (0.5),       rendering cost: the picture's sharpness and frame
draw_every (1)                          rate, not what it shows
study items' ``group`` (general),       analysis grouping, and "must be answered"
``optional`` (false)
study free-text ``max_length`` (2000)   longest answer accepted, characters
study blocks' ``questionnaire_after``   absent: no questionnaire after the block
study.participant_id.pattern            which ids are accepted (default P01..P999)
tasks' ``amplitude_m``, ``period_s``    absent for a static task, which does not move;
                                        required for moving tasks
======================================  =====================================================

Settings whose cost makes a session impossible are refused with the bound: a physics step below
:data:`~coadapt_study.protocol.control.MIN_TIMESTEP_S`, and an episode of more than
:data:`MAX_EPISODE_PHYSICS_STEPS` physics steps or :data:`MAX_EPISODE_AGENT_TICKS` agent ticks.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from coadapt_study.protocol.base import StrictModel
from coadapt_study.protocol.control import ControllerConfig, RobotConfig, SceneConfig, TasksConfig
from coadapt_study.protocol.human import HumanConfig
from coadapt_study.protocol.learning import LearningConfig
from coadapt_study.protocol.online import OnlineConfig
from coadapt_study.protocol.study import StudyConfig

#: Most physics steps in one episode: 120 s at 2 kHz (about 3 s of CPU for the physics alone, before
#: PPO); the shipped tasks take 4000-6000.
MAX_EPISODE_PHYSICS_STEPS = 240_000
#: Most agent ticks in one episode (PPO's rollout buffer holds one episode): 120 s at 50 Hz.
MAX_EPISODE_AGENT_TICKS = 6000


class Protocol(StrictModel):
    """A whole study protocol (``protocols/coadaptation.yaml``); every section is required."""

    name: Annotated[str, Field(min_length=1, max_length=100)] = Field(
        description="the protocol's name, recorded in every manifest"
    )
    version: Annotated[str, Field(min_length=1, max_length=64)] = Field(
        description="the protocol's version (a changed study is a new version)"
    )
    robot: RobotConfig = Field(description="the arm and its tool")
    scene: SceneConfig = Field(description="physics settings and the work surface")
    controller: ControllerConfig = Field(description="the operational-space impedance controller (eqs. 1-7)")
    tasks: TasksConfig = Field(description="the references of Tasks 1-3")
    learning: LearningConfig = Field(description="the agent: rate, actions, reward, PPO, evaluation")
    human: HumanConfig = Field(description="the human side: feedback, devices, display")
    study: StudyConfig = Field(description="the participant-facing procedure")
    online: OnlineConfig = Field(
        description="the browser session (coadapt serve): latency limit, message bounds"
    )

    @property
    def physics_steps_per_tick(self) -> int:
        """Physics steps per agent tick, ``learning.tick_s / scene.timestep_s`` (a whole number >= 1 in a
        validated protocol: :meth:`_rates_fit` refuses any other)."""
        return round(self.learning.tick_s / self.scene.timestep_s)

    @model_validator(mode="after")
    def _rates_fit(self) -> Protocol:
        """The agent tick is a whole number of physics steps, and every task lasts at least 10 ticks and
        at most the episode bounds in physics steps and agent ticks."""
        dt = self.scene.timestep_s
        tick_s = self.learning.tick_s
        substeps = self.physics_steps_per_tick
        if substeps < 1 or abs(substeps * dt - tick_s) > 1e-9:
            raise ValueError(
                f"learning.agent_rate_hz = {self.learning.agent_rate_hz:g} Hz is not an integer divisor of "
                f"the physics rate 1/scene.timestep_s = {1.0 / dt:g} Hz"
            )
        for task in (1, 2, 3):
            duration = self.tasks.get(task).duration_s
            ticks = round(duration / tick_s)
            if ticks < 10:
                raise ValueError(
                    f"tasks.task{task}.duration_s = {duration:g} s is shorter than 10 agent ticks "
                    f"({10 * tick_s:g} s at {self.learning.agent_rate_hz:g} Hz)"
                )
            if ticks > MAX_EPISODE_AGENT_TICKS:
                raise ValueError(
                    f"tasks.task{task}.duration_s = {duration:g} s is {ticks} agent ticks at "
                    f"{self.learning.agent_rate_hz:g} Hz, more than the {MAX_EPISODE_AGENT_TICKS} an "
                    "episode may have"
                )
            steps = ticks * substeps
            if steps > MAX_EPISODE_PHYSICS_STEPS:
                raise ValueError(
                    f"tasks.task{task}.duration_s = {duration:g} s is {steps} physics steps of "
                    f"scene.timestep_s = {dt:g} s, more than the {MAX_EPISODE_PHYSICS_STEPS} an episode "
                    "may have"
                )
        return self
