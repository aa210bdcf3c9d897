"""The start-up checks of a session (:class:`~coadapt_study.study.session.run.Session` mixes them in): they
read, never write, and refuse in one line before consent what the session could not finish.

The answers file in full, someone to answer what the device cannot, the files the session will write
besides its data (``--screenshot``, ``--screenshot-dir``, ``--rerun-save``), the state of the participant's
data (a started task needs ``--resume``), and a later session's protocol, overrides and device against the
ones the participant started with.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from coadapt_study.errors import ParticipantError, ProtocolError
from coadapt_study.human.devices import HumanDevice
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.protocol.study import Questionnaire, StudyConfig, TaskBlock
from coadapt_study.recording.folders import check_output_path
from coadapt_study.recording.readers import read_episodes, read_manifest, read_questionnaires
from coadapt_study.recording.records import MANIFEST_FILE, Phase
from coadapt_study.recording.repair import interrupted_create
from coadapt_study.study.participants import Registry, choose_condition
from coadapt_study.study.questionnaire import answer_from_mapping, load_answers
from coadapt_study.study.session.consent import consent_recorded
from coadapt_study.study.terminal import Terminal

#: The answers file's consent section (``consent: {given: yes}``) and the values it accepts.
CONSENT_KEY = "consent"
CONSENT_YES = frozenset({"yes", "true", "1"})
CONSENT_VALUES = CONSENT_YES | {"no", "false", "0"}


class StartupChecks:
    """Checks on what a session was given, before anything is recorded."""

    opts: Any  # SessionOptions
    term: Terminal
    source: ProtocolSource
    protocol: Protocol
    study: StudyConfig
    pid: str
    device: HumanDevice
    show_display: bool
    folder: Path
    data: Path
    blocks: list[TaskBlock]
    answers: dict[str, dict[str, Any]] | None
    registry: Registry

    def _load_answers(self, path: Path) -> dict[str, dict[str, Any]]:
        """Read the answers file and validate every answer in it now, not when its questionnaire comes."""
        qs = [self.study.pre_questionnaire, self.study.post_questionnaire]
        answers = load_answers(path, [q.id for q in qs] + [CONSENT_KEY])
        for q in qs:
            if q.id in answers:
                try:
                    answer_from_mapping(q, answers[q.id])
                except ProtocolError as exc:
                    raise ProtocolError(f"{path}: {exc}") from None
        if CONSENT_KEY in answers:
            given = str(answers[CONSENT_KEY].get("given", "")).strip().lower()
            if given not in CONSENT_VALUES:
                raise ProtocolError(
                    f"{path}: consent.given must be one of {sorted(CONSENT_VALUES)} (got {given!r})"
                )
        return answers

    def _check_someone_answers(self) -> None:
        """Refuse before consent a session whose consent or questionnaires would be asked at a terminal
        where no one can answer (standard input closed or /dev/null: a job without input), instead of
        failing at the first question after consent was recorded."""
        if self.device.answers_questionnaires or self.show_display or self.opts.screenshot_dir:
            return
        if self.term.can_answer():
            return
        given = set(self.answers or {})
        asked = [q.id for q in self._needed_questionnaires() if q.id not in given]
        exists = (self.folder / MANIFEST_FILE).exists()
        if CONSENT_KEY not in given and not (
            exists and consent_recorded(self.folder, self.study.consent.version)
        ):
            asked.insert(0, CONSENT_KEY)
        if exists:
            done = read_questionnaires(self.folder)
            asked = [q for q in asked if q == CONSENT_KEY or not self._answered_all(done, q)]
        if asked:
            raise ParticipantError(
                f"--device {self.opts.device} answers no questions and no one can at this terminal (standard "
                f"input is closed or /dev/null): give {', '.join(asked)} in --answers"
            )

    def _check_output_paths(self) -> None:
        """Refuse before consent an output the session could not write after it: ``--screenshot`` (a
        .png file), ``--screenshot-dir`` (a folder) and ``--rerun-save`` (an .rrd file) must be of that
        kind where they exist, and be creatable (their nearest existing folder writable) where not."""
        for option, path, suffix in (
            ("--screenshot", self.opts.screenshot, ".png"),
            ("--screenshot-dir", self.opts.screenshot_dir, None),
            ("--rerun-save", self.opts.rerun_save, ".rrd"),
        ):
            if path is not None:
                check_output_path(option, Path(path), suffix)

    def _needed_questionnaires(self) -> list[Questionnaire]:
        """The pre-questionnaire and those after the requested blocks."""
        after = [
            self.study.questionnaire(b.questionnaire_after) for b in self.blocks if b.questionnaire_after
        ]
        return [self.study.pre_questionnaire, *after]

    def _answered_all(self, done: Any, questionnaire_id: str) -> bool:
        have = set(done.loc[done["questionnaire"] == questionnaire_id, "item"])
        return all(i.id in have for i in self.study.questionnaire(questionnaire_id).items)

    def _existing_state(self) -> dict[int, str]:
        """Per requested task: 'none', 'partial' (human episodes, no test) or 'done' (test recorded)."""
        state = {b.task: "none" for b in self.blocks}
        if not (self.folder / MANIFEST_FILE).exists():
            return state

        eps = read_episodes(self.folder)
        for b in self.blocks:
            rows = eps[eps["task"] == b.task]
            if (rows["phase"] == Phase.TEST).any():
                state[b.task] = "done"
            elif len(rows):
                state[b.task] = "partial"
        return state

    def _check_can_start(self, state: dict[int, str]) -> None:
        exists = (self.folder / MANIFEST_FILE).exists()
        unstarted = interrupted_create(self.folder)  # cleared by the recorder under the lock
        if self.folder.exists() and not exists and not unstarted and any(self.folder.iterdir()):
            raise ParticipantError(f"{self.folder}: holds files but no {MANIFEST_FILE}; refusing to mix data")
        if self.opts.resume and not exists:
            raise ParticipantError(f"--resume: participant {self.pid} has no data in {self.data}")
        if exists:
            self._check_same_study()
        if not self.opts.resume:
            started = [t for t, s in state.items() if s != "none"]
            if started:
                raise ParticipantError(
                    f"participant {self.pid} already has data for task {started[0]} in {self.folder}; "
                    "use --resume to continue"
                )
        if not exists:
            choose_condition(self.registry, self.study.conditions, self.pid, self.study.assignment.seed)

    def _check_same_study(self) -> None:
        """A participant's later sessions run the protocol (by content) and the device they started with."""
        manifest = read_manifest(self.folder)
        started = manifest.get("protocol_sha256")
        now = self.source.sha256()
        if started is not None and started != now:
            changed = changed_fields(manifest.get("protocol"), self.protocol.model_dump(mode="json"))
            what = (
                f"changed: {', '.join(changed[:3])}{' …' if len(changed) > 3 else ''}"
                if changed
                else ("the same values; only comments or formatting differ")
            )
            before = manifest.get("protocol_overrides") or []
            if before != self.source.override_texts:
                shown = " ".join(f"--set {o}" for o in before) or "none"
                what += f"; --set then: {shown}"
            raise ParticipantError(
                f"{self.source.describe()}: differs from the protocol {self.pid} started with "
                f"({manifest.get('protocol_file')}, sha256 {str(started)[:12]}, now {now[:12]}; {what}); "
                "continue with the original protocol and overrides or use a new participant id"
            )
        device = manifest.get("device")
        if device is not None and device != self.opts.device:
            raise ParticipantError(
                f"--device {self.opts.device}: {self.pid} started with --device {device}; "
                "a participant keeps their device"
            )


def changed_fields(old: Any, new: Any, prefix: str = "") -> list[str]:
    """Dotted paths where two protocol dumps differ (``tasks.task1.reference_force_n``)."""
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[str] = []
        for key in sorted(set(old) | set(new), key=str):
            out += changed_fields(old.get(key), new.get(key), f"{prefix}{key}.")
        return out
    return [] if old == new else [prefix.rstrip(".") or "<protocol>"]
