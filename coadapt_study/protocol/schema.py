"""The top-level protocol: every number that defines a study, validated on load and frozen."""

from __future__ import annotations

from pydantic import Field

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
