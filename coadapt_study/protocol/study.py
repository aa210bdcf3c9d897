"""The ``study:`` section of a protocol: consent, questionnaires, training, task blocks, conditions.

The content (consent text, questionnaire items) lives in YAML (``protocols/coadaptation.yaml``); these
models only check its shape. Relative file references (the consent text) are resolved against the
protocol file's folder, passed as ``context={"base_dir": ...}`` when validating.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, PrivateAttr, ValidationInfo, field_validator, model_validator

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.base import StrictModel

#: Item, questionnaire and condition ids: stable snake_case (they become column values in the data).
SNAKE_ID = r"^[a-z][a-z0-9_]*$"
SnakeId = Annotated[str, Field(pattern=SNAKE_ID, max_length=64)]

#: P01..P99 and P100..P999 (P00, P0, P1000 and lower-case ids are invalid).
DEFAULT_PARTICIPANT_PATTERN = r"^P(0[1-9]|[1-9][0-9]{1,2})$"


class ConsentConfig(StrictModel):
    """The informed-consent text shown before anything is recorded.

    ``file`` is relative to the protocol file. When validated with a ``base_dir`` in the context, the file
    must exist and its text is loaded (``text``, ``text_sha256``).
    """

    file: Path
    version: Annotated[str, Field(min_length=1)]

    _text: str | None = PrivateAttr(default=None)

    @field_validator("version", mode="before")
    @classmethod
    def _version_as_str(cls, value: Any) -> Any:
        """Accept ``version: 1`` in YAML as the string ``"1"``."""
        return str(value) if isinstance(value, int) and not isinstance(value, bool) else value

    @model_validator(mode="after")
    def _load_text(self, info: ValidationInfo) -> ConsentConfig:
        base_dir = (info.context or {}).get("base_dir")
        if base_dir is not None:
            path = self.resolve(base_dir)
            if not path.is_file():
                raise ValueError(f"consent file not found: {path}")
            try:
                self._text = path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise ValueError(f"consent file unreadable: {path}: {exc}") from None
            if not self._text.strip():
                raise ValueError(f"consent file is empty: {path}")
        return self

    def resolve(self, base_dir: str | Path) -> Path:
        """Absolute path of the consent file, ``file`` taken relative to ``base_dir``."""
        return self.file if self.file.is_absolute() else Path(base_dir) / self.file

    @property
    def text(self) -> str:
        """The consent text (loaded at validation; needs a ``base_dir`` in the validation context)."""
        if self._text is None:
            raise ProtocolError(
                f"study.consent.file: text of {self.file} not loaded (validate the protocol with a base_dir)"
            )
        return self._text

    @property
    def text_sha256(self) -> str:
        """SHA-256 of the consent text as shown (UTF-8), for the consent event and the manifest."""
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()


class _Item(StrictModel):
    """Fields every questionnaire item has."""

    id: SnakeId
    text: Annotated[str, Field(min_length=1)]
    group: SnakeId = "general"  # analysis groups items by this, e.g. feedback, adaptation, agency_trust
    optional: bool = False  # an empty answer skips the item


class LikertItem(_Item):
    """A statement rated on a 5-point scale; ``anchors`` label the points 1..5 in order."""

    type: Literal["likert"] = "likert"
    scale: Literal[5] = 5
    anchors: list[Annotated[str, Field(min_length=1)]] = Field(
        default_factory=lambda: ["Strongly disagree", "Disagree", "Neutral", "Agree", "Strongly agree"]
    )

    @model_validator(mode="after")
    def _anchors_match_scale(self) -> LikertItem:
        if len(self.anchors) != self.scale:
            raise ValueError(f"item {self.id}: {len(self.anchors)} anchors for a {self.scale}-point scale")
        return self


class ChoiceItem(_Item):
    """One option out of a list (the recorded value is the option's text, e.g. ``25-34``)."""

    type: Literal["choice"] = "choice"
    options: list[Annotated[str, Field(min_length=1)]] = Field(min_length=2)

    @field_validator("options")
    @classmethod
    def _unique_options(cls, options: list[str]) -> list[str]:
        lowered = [o.casefold() for o in options]
        if len(set(lowered)) != len(lowered):
            raise ValueError(f"duplicate options in {options}")
        return options


class FreeTextItem(_Item):
    """An open-ended answer (one line of text)."""

    type: Literal["free_text"] = "free_text"
    max_length: Annotated[int, Field(ge=1, le=100_000)] = 2000  # characters


QuestionnaireItem = Annotated[LikertItem | ChoiceItem | FreeTextItem, Field(discriminator="type")]


class Questionnaire(StrictModel):
    """An ordered list of items with unique ids."""

    id: SnakeId
    title: Annotated[str, Field(min_length=1)]
    instructions: str = ""
    items: list[QuestionnaireItem] = Field(min_length=1)

    @field_validator("items")
    @classmethod
    def _unique_ids(cls, items: list[QuestionnaireItem]) -> list[QuestionnaireItem]:
        seen: set[str] = set()
        for item in items:
            if item.id in seen:
                raise ValueError(f"duplicate item id {item.id!r}")
            seen.add(item.id)
        return items

    def item(self, item_id: str) -> QuestionnaireItem:
        """The item with id ``item_id`` (ProtocolError if there is none)."""
        for it in self.items:
            if it.id == item_id:
                return it
        raise ProtocolError(f"questionnaire {self.id}: no item {item_id!r}")

    @property
    def item_ids(self) -> list[str]:
        """Item ids in order."""
        return [it.id for it in self.items]


class ConditionConfig(StrictModel):
    """A feedback condition between participants."""

    id: SnakeId
    label: Annotated[str, Field(min_length=1)]
    vibrotactile: bool  # the pad rumbles (eq. 13); the visual display is always on
    cap: Annotated[int, Field(ge=1, le=100_000)]  # maximum number of participants assigned to this condition


class AssignmentConfig(StrictModel):
    """How new participants are assigned to conditions (see ``study.participants.assign_condition``)."""

    method: Literal["counterbalanced"] = "counterbalanced"
    seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = (
        0  # seeds the permutation that breaks ties between equally filled conditions
    )


class ParticipantIdConfig(StrictModel):
    """The form of pseudonymous participant ids (a regular expression matched against the whole id)."""

    pattern: str = DEFAULT_PARTICIPANT_PATTERN

    @field_validator("pattern")
    @classmethod
    def _compiles(cls, pattern: str) -> str:
        try:
            re.compile(pattern)
        except re.error as exc:
            raise ValueError(f"not a regular expression: {exc}") from None
        return pattern


class TaskBlock(StrictModel):
    """One task of the session: co-adaptive training for up to ``max_episodes`` human episodes."""

    task: Literal[1, 2, 3]
    max_episodes: Annotated[int, Field(ge=1, le=1000)]  # human episodes; the participant may end earlier
    selected_only: bool = False  # run only for participants the experimenter selects (Task 3)
    questionnaire_after: SnakeId | None = None  # id of a questionnaire administered after this block


class RetrainPlan(StrictModel):
    """Autonomous fine-tuning of human-trained models (section III.C/D), as ``coadapt simulate`` runs it.

    ``select``: ``worst_failed`` (the participant with the highest test MAE among those who failed the
    task, as in III.C), ``failed`` (every failed participant), ``all`` (every participant who did the
    task, as for Task 3's human-initialised fine-tuning).
    """

    task: Literal[1, 2, 3]
    episodes: Annotated[int, Field(ge=1, le=100_000)]
    select: Literal["worst_failed", "failed", "all"]


class SelectionConfig(StrictModel):
    """How participants are picked for ``selected_only`` blocks in a simulated study (the paper: the
    best and the worst performer of ``by_task``'s test episode)."""

    method: Literal["best_and_worst"] = "best_and_worst"
    by_task: Literal[1, 2] = 2


class TrainingStep(StrictModel):
    """The training before the tasks: an explanation and a demonstration sweep of the rumble feedback."""

    explanation: Annotated[str, Field(min_length=1)]
    rumble_sweep_errors_n: list[Annotated[float, Field(ge=-500, le=500)]] = Field(
        min_length=1, max_length=100
    )  # force errors f_ref - f_meas shown in turn, N
    sweep_step_s: Annotated[float, Field(gt=0, le=60)] = 2.0  # time each error is held, s


class StudyConfig(StrictModel):
    """The participant-facing procedure: consent ▶ pre-questionnaire ▶ training ▶ blocks ▶ scoring.

    The post-questionnaire is administered after the block whose ``questionnaire_after`` names it.
    """

    consent: ConsentConfig
    pre_questionnaire: Questionnaire
    post_questionnaire: Questionnaire
    training: TrainingStep
    blocks: list[TaskBlock] = Field(min_length=1)
    conditions: list[ConditionConfig] = Field(min_length=1)
    assignment: AssignmentConfig = Field(default_factory=AssignmentConfig)
    selection: SelectionConfig = Field(default_factory=SelectionConfig)
    retrain: list[RetrainPlan] = Field(default_factory=list)
    participant_id: ParticipantIdConfig = Field(default_factory=ParticipantIdConfig)

    @model_validator(mode="after")
    def _consistent(self) -> StudyConfig:
        if self.pre_questionnaire.id == self.post_questionnaire.id:
            raise ValueError(f"pre- and post-questionnaire share the id {self.pre_questionnaire.id!r}")
        tasks = [b.task for b in self.blocks]
        if len(set(tasks)) != len(tasks):
            raise ValueError(f"blocks: a task appears twice in {tasks}")
        known = {self.pre_questionnaire.id, self.post_questionnaire.id}
        for block in self.blocks:
            if block.questionnaire_after is not None and block.questionnaire_after not in known:
                raise ValueError(
                    f"blocks: task {block.task} questionnaire_after {block.questionnaire_after!r} "
                    f"is not one of {sorted(known)}"
                )
        ids = [c.id for c in self.conditions]
        if len(set(ids)) != len(ids):
            raise ValueError(f"conditions: duplicate id in {ids}")
        return self

    def questionnaire(self, questionnaire_id: str) -> Questionnaire:
        """The pre- or post-questionnaire with this id (ProtocolError otherwise)."""
        for q in (self.pre_questionnaire, self.post_questionnaire):
            if q.id == questionnaire_id:
                return q
        raise ProtocolError(f"study: no questionnaire {questionnaire_id!r}")

    def condition(self, condition_id: str) -> ConditionConfig:
        """The condition with this id (ProtocolError otherwise)."""
        for c in self.conditions:
            if c.id == condition_id:
                return c
        raise ProtocolError(f"study.conditions: no condition {condition_id!r}")

    def block(self, task: int) -> TaskBlock:
        """The block of ``task`` (ProtocolError otherwise)."""
        for b in self.blocks:
            if b.task == task:
                return b
        raise ProtocolError(f"study.blocks: no block for task {task}")
