"""The top-level protocol: every number that defines a study, validated on load and frozen."""

from __future__ import annotations

from pydantic import Field, model_validator

from coadapt_study.protocol.base import StrictModel
from coadapt_study.protocol.control import ControllerConfig, RobotConfig, SceneConfig, TasksConfig
from coadapt_study.protocol.human import HumanConfig
from coadapt_study.protocol.learning import LearningConfig
from coadapt_study.protocol.study import StudyConfig


class Protocol(StrictModel):
    """A whole study protocol (``protocols/coadaptation.yaml``).

    Every section has the paper's defaults except ``study`` (consent text, questionnaires, blocks),
    which only a protocol file provides; ``Protocol()`` is enough for simulation and training.
    """

    name: str = "coadaptation"
    version: str = "1"
    robot: RobotConfig = Field(default_factory=RobotConfig)
    scene: SceneConfig = Field(default_factory=SceneConfig)
    controller: ControllerConfig = Field(default_factory=ControllerConfig)
    tasks: TasksConfig = Field(default_factory=TasksConfig)
    learning: LearningConfig = Field(default_factory=LearningConfig)
    human: HumanConfig = Field(default_factory=HumanConfig)
    study: StudyConfig | None = None

    @model_validator(mode="after")
    def _rates_fit(self) -> Protocol:
        """The agent tick is a whole number of physics steps, and every task lasts at least 10 ticks."""
        dt = self.scene.timestep_s
        tick_s = self.learning.tick_s
        substeps = round(tick_s / dt)
        if substeps < 1 or abs(substeps * dt - tick_s) > 1e-9:
            raise ValueError(
                f"learning.agent_rate_hz = {self.learning.agent_rate_hz:g} Hz is not an integer divisor of "
                f"the physics rate 1/scene.timestep_s = {1.0 / dt:g} Hz"
            )
        for task in (1, 2, 3):
            duration = self.tasks.get(task).duration_s
            if round(duration / tick_s) < 10:
                raise ValueError(
                    f"tasks.task{task}.duration_s = {duration:g} s is shorter than 10 agent ticks "
                    f"({10 * tick_s:g} s at {self.learning.agent_rate_hz:g} Hz)"
                )
        return self
