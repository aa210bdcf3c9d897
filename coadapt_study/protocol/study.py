"""The ``study:`` section of a protocol: consent, questionnaires, training, task blocks, conditions.

The content (consent text, questionnaire items) lives in YAML (``protocols/coadaptation.yaml``); these
models check its shape. File references (the consent text) are resolved against the protocol file's
folder, passed as ``context={"base_dir": ...}`` when validating, and must stay inside it.

What a participant reads, answers and does, and what a simulated study runs, is required. Defaults are
kept only where leaving a field out has one plain meaning that changes neither: an item is answered
(``optional: false``) and grouped as ``general`` in the analysis, a free-text answer is at most 2000
characters, a block is followed by no questionnaire, ids follow the default pattern (P01..P999).
"""

from __future__ import annotations

import functools
import hashlib
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import interegular
from pydantic import Field, PrivateAttr, ValidationInfo, field_validator, model_validator

from coadapt_study.errors import CoadaptError, ProtocolError
from coadapt_study.protocol.base import Bool, Float, Int, StrictModel
from coadapt_study.protocol.files import MAX_CONSENT_BYTES, read_bounded_text, resolve_inside
from coadapt_study.protocol.learning import TaskNumber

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

    file: Path = Field(
        description="the consent text (Markdown), relative to the protocol's folder and inside it"
    )
    version: Annotated[str, Field(min_length=1, max_length=64)] = Field(
        description="the consent text's version, recorded with the consent (a new text is a new version)"
    )

    _text: str | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _load_text(self, info: ValidationInfo) -> ConsentConfig:
        base_dir = (info.context or {}).get("base_dir")
        if base_dir is not None:
            path = resolve_inside(base_dir, self.file, "consent file")
            try:
                self._text = read_bounded_text(path, limit=MAX_CONSENT_BYTES, what="consent file")
            except CoadaptError as exc:
                raise ValueError(str(exc)) from None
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

    id: SnakeId = Field(description="stable snake_case id (a column value in the data)")
    text: Annotated[str, Field(min_length=1, max_length=2000)] = Field(description="the item as shown")
    group: SnakeId = Field(
        "general", description="the analysis groups items by this, e.g. feedback, adaptation, agency_trust"
    )
    optional: Bool = Field(False, description="true: the participant may skip the item")


class LikertItem(_Item):
    """A statement rated on a 5-point scale; ``anchors`` label the points 1..5 in order."""

    type: Literal["likert"] = Field(description="a statement rated on a 5-point scale")
    scale: Literal[5] = Field(5, description="points of the scale (5)")
    anchors: list[Annotated[str, Field(min_length=1, max_length=200)]] = Field(
        description="labels of the points 1..5, in order"
    )

    @model_validator(mode="after")
    def _anchors_match_scale(self) -> LikertItem:
        if len(self.anchors) != self.scale:
            raise ValueError(f"item {self.id}: {len(self.anchors)} anchors for a {self.scale}-point scale")
        return self


class ChoiceItem(_Item):
    """One option out of a list (the recorded value is the option's text, e.g. ``25-34``)."""

    type: Literal["choice"] = Field(description="one option out of a list")
    options: list[Annotated[str, Field(min_length=1, max_length=200)]] = Field(
        min_length=2, description="the options; the recorded value is the option's text"
    )

    @field_validator("options")
    @classmethod
    def _unique_options(cls, options: list[str]) -> list[str]:
        lowered = [o.casefold() for o in options]
        if len(set(lowered)) != len(lowered):
            raise ValueError(f"duplicate options in {options}")
        return options


class FreeTextItem(_Item):
    """An open-ended answer (one line of text)."""

    type: Literal["free_text"] = Field(description="an open-ended answer (one line of text)")
    max_length: Annotated[Int, Field(ge=1, le=100_000)] = Field(
        2000, description="longest answer, characters"
    )


QuestionnaireItem = Annotated[LikertItem | ChoiceItem | FreeTextItem, Field(discriminator="type")]


class Questionnaire(StrictModel):
    """An ordered list of items with unique ids."""

    id: SnakeId = Field(description="stable snake_case id (a column value in the data)")
    title: Annotated[str, Field(min_length=1, max_length=200)] = Field(description="the page title shown")
    instructions: Annotated[str, Field(max_length=10_000)] = Field(
        description="shown before the first item (may be empty)"
    )
    items: list[QuestionnaireItem] = Field(min_length=1, description="the items, in order")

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

    id: SnakeId = Field(description="stable snake_case id (a column value in the data)")
    label: Annotated[str, Field(min_length=1, max_length=200)] = Field(description="the condition's name")
    vibrotactile: Bool = Field(description="the pad rumbles (eq. 13); the visual display is always on")
    cap: Annotated[Int, Field(ge=1, le=100_000)] = Field(
        description="most participants assigned to this condition"
    )


class AssignmentConfig(StrictModel):
    """How new participants are assigned to conditions (see ``study.participants.assign_condition``)."""

    method: Literal["counterbalanced"] = Field(description="how new participants get a condition")
    seed: Annotated[Int, Field(ge=0, le=2**31 - 1)] = Field(
        description="seeds the permutation that breaks ties between equally filled conditions"
    )


#: The largest product of a participant-id pattern's ``{m,n}`` repeat counts (:func:`unsafe_id_admitted`).
MAX_ID_REPEATS = 1000
_REPEAT = re.compile(r"(?<!\\)\{(\d+)(?:,(\d*))?\}")


@functools.cache
def _unsafe_ids() -> Any:
    """The automaton of ids no participant folder may have: with a path separator or NUL, ``.``, ``..``
    or the empty id."""
    return interegular.parse_pattern(r".*[/\\\x00].*|\.\.?|").to_fsm()


def unsafe_id_admitted(pattern: str) -> str | None:
    """An id ``pattern`` admits (matched against the whole id) that is no plain folder name, or None.

    Decided on the pattern's automaton (interegular), not by trying examples. A leading ``^`` and a
    trailing ``$`` are dropped first (they are implied by matching the whole id); a pattern the automaton
    cannot be built for (back-references, anchors inside) raises ValueError saying so, and so does one
    whose ``{m,n}`` repeat counts multiply past :data:`MAX_ID_REPEATS` (the automaton grows with their
    product: this keeps the check within milliseconds).
    """
    product = 1
    for low, high in _REPEAT.findall(pattern):
        product *= max(1, int(high or low))
        if product > MAX_ID_REPEATS:
            raise ValueError(
                f"repeat counts {{m,n}} multiply past {MAX_ID_REPEATS}; a participant id needs no more"
            )
    try:
        overlap = id_automaton(pattern) & _unsafe_ids()
    except Exception as exc:  # interegular raises its own Unsupported/ParseError types
        raise ValueError(
            f"cannot be checked for path-safe ids ({' '.join(str(exc).split())}); "
            "use plain character classes, groups and repeats"
        ) from None
    if overlap.empty():
        return None
    return "".join(str(c) for c in next(iter(overlap.strings())))


@functools.cache
def id_automaton(pattern: str) -> Any:
    """The finite automaton (interegular) of the ids ``pattern`` admits as a whole, a leading ``^`` and a
    trailing ``$`` dropped. Ids are matched on it, not with ``re``: an automaton takes one step per
    character whatever the pattern, where ``re`` backtracks exponentially on patterns such as ``(P+)+Q``.
    Raises what interegular raises for a pattern it cannot build (refused when the protocol is loaded)."""
    core = pattern[1:] if pattern.startswith("^") else pattern
    if core.endswith("$") and not core.endswith("\\$"):
        core = core[:-1]
    return interegular.parse_pattern(core).to_fsm()


def id_matches(pattern: str, participant: str) -> bool:
    """Whether the whole id ``participant`` matches ``pattern`` (in time linear in the id's length)."""
    return bool(id_automaton(pattern).accepts(participant))


class ParticipantIdConfig(StrictModel):
    """The form of pseudonymous participant ids (a regular expression matched against the whole id).

    Each id names a folder, so a pattern that admits a path separator, ``.``, ``..`` or the empty id is
    refused (:func:`unsafe_id_admitted`)."""

    pattern: Annotated[str, Field(max_length=200)] = Field(
        DEFAULT_PARTICIPANT_PATTERN,
        description="regular expression the whole participant id must match (default P01..P999)",
    )

    @field_validator("pattern")
    @classmethod
    def _compiles(cls, pattern: str) -> str:
        try:
            re.compile(pattern)
        except re.error as exc:
            raise ValueError(f"not a regular expression: {exc}") from None
        bad = unsafe_id_admitted(pattern)
        if bad is not None:
            raise ValueError(
                f"admits the id {bad!r}, which is not a plain folder name (no '/', '\\', '.', '..')"
            )
        return pattern


class TaskBlock(StrictModel):
    """One task of the session: co-adaptive training for up to ``max_episodes`` human episodes."""

    task: TaskNumber = Field(description="the task of this block, 1 to 3")
    max_episodes: Annotated[Int, Field(ge=1, le=1000)] = Field(
        description="most human episodes of the block (the participant may end earlier)"
    )
    selected_only: Bool = Field(description="true: run only for participants the experimenter selects")
    questionnaire_after: SnakeId | None = Field(
        None, description="id of the questionnaire administered after this block (none when absent)"
    )


class RetrainPlan(StrictModel):
    """Autonomous fine-tuning of human-trained models (section III.C/D), as ``coadapt simulate`` runs it.

    ``select``: ``worst_failed`` (the participant with the highest test MAE among those who failed the
    task, as in III.C), ``failed`` (every failed participant), ``all`` (every participant who did the
    task, as for Task 3's human-initialised fine-tuning).
    """

    task: TaskNumber = Field(description="the task whose human-trained models are continued")
    episodes: Annotated[Int, Field(ge=1, le=100_000)] = Field(description="autonomous episodes of each")
    select: Literal["worst_failed", "failed", "all"] = Field(description="which participants' models")


class SelectionConfig(StrictModel):
    """How participants are picked for ``selected_only`` blocks in a simulated study (the paper: the
    best and the worst performer of ``by_task``'s test episode)."""

    method: Literal["best_and_worst"] = Field(description="how participants are picked")
    by_task: Annotated[Int, Field(ge=1, le=2)] = Field(description="the task whose test episode ranks them")


class TrainingStep(StrictModel):
    """The training before the tasks: an explanation and a demonstration sweep of the rumble feedback."""

    explanation: Annotated[str, Field(min_length=1, max_length=10_000)] = Field(
        description="the task explained to the participant"
    )
    rumble_sweep_errors_n: list[Annotated[Float, Field(ge=-500, le=500)]] = Field(
        min_length=1, max_length=100, description="force errors f_ref - f_meas demonstrated in turn, N"
    )
    sweep_step_s: Annotated[Float, Field(gt=0, le=60)] = Field(description="each error is held this long, s")


class StudyConfig(StrictModel):
    """The participant-facing procedure: consent ▶ pre-questionnaire ▶ training ▶ blocks ▶ scoring.

    The post-questionnaire is administered after the block whose ``questionnaire_after`` names it.
    """

    consent: ConsentConfig = Field(description="the informed-consent text shown before anything is recorded")
    pre_questionnaire: Questionnaire = Field(description="administered before the training")
    post_questionnaire: Questionnaire = Field(description="administered after the block that names it")
    training: TrainingStep = Field(description="the explanation and the rumble demonstration")
    blocks: list[TaskBlock] = Field(min_length=1, description="the task blocks, in order")
    conditions: list[ConditionConfig] = Field(min_length=1, description="the feedback conditions")
    assignment: AssignmentConfig = Field(description="how participants are assigned to conditions")
    selection: SelectionConfig = Field(description="who runs the selected_only blocks in a simulated study")
    retrain: list[RetrainPlan] = Field(
        description="autonomous fine-tuning `coadapt simulate` runs (may be [])"
    )
    participant_id: ParticipantIdConfig = Field(
        default_factory=ParticipantIdConfig, description="the form of participant ids"
    )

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
        if not any(b.questionnaire_after == self.post_questionnaire.id for b in self.blocks):
            raise ValueError(
                f"blocks: no block has questionnaire_after {self.post_questionnaire.id!r}, so the "
                "post-questionnaire would never be administered"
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
