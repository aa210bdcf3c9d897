"""``coadapt run``: one participant through the protocol (or one task block of it).

Order: consent ▶ pre-questionnaire ▶ training (task explanation, rumble demonstration) ▶ task blocks
(co-adaptive training within the episode limit, ended early on the participant's "end early", then a
scored autonomous test episode) ▶ the post-questionnaire after the block that names it ▶ done.

Start-up checks come first and write nothing: the protocol, the participant id, the device spec, the
state of existing data (a task that already has data is refused unless ``resume``). No folder is
created and nothing is recorded before consent is given for the protocol's consent version.
The same loop serves a person (wall-clock paced, display on), the synthetic participant (as fast as
the CPU allows, answering the questionnaires itself) and the scripted device; only the device and the
pacing differ.
"""

from __future__ import annotations

import pickle
import subprocess
import time
import zlib
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coadapt_study import __version__
from coadapt_study.errors import ConsentError, DeviceError, ParticipantError, ProtocolError
from coadapt_study.human.channel import DisplayPercept, HumanChannel
from coadapt_study.human.devices import DEVICE_SPECS, HumanDevice, make_device
from coadapt_study.human.feedback import vibrotactile_intensity
from coadapt_study.protocol.loader import default_protocol_path, load_protocol, protocol_hash
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.study import ConditionConfig, Questionnaire, StudyConfig, TaskBlock
from coadapt_study.recording.datapackage import software_versions
from coadapt_study.recording.readers import read_events
from coadapt_study.recording.recorder import ParticipantRecorder, participant_folder
from coadapt_study.recording.records import MANIFEST_FILE
from coadapt_study.study.block import TEST, BlockOutcome, BlockRunner, load_state
from coadapt_study.study.consent import consent_event_fields, consent_recorded, request_consent
from coadapt_study.study.participants import (
    Registry,
    assign_condition,
    choose_condition,
    validate_participant_id,
)
from coadapt_study.study.questionnaire import answer_from_mapping, ask_questionnaire, load_answers
from coadapt_study.study.terminal import Terminal

PERSON_DEVICES = ("ps4", "keyboard")
TRAINING_EVENT = "training_done"


@dataclass
class SessionOptions:
    """What ``coadapt run`` was asked to do."""

    participant: str
    task: int | None = None
    protocol_path: Path | None = None
    device: str = "synthetic"
    data: Path = Path("participants")
    resume: bool = False
    answers: Path | None = None
    display: bool | None = None  # None: on for a person's device, off for synthetic/scripted
    seed: int | None = None  # None: derived from the participant id (stable)
    screenshot: Path | None = None  # save one display frame (first episode) as PNG


@dataclass
class SessionResult:
    """What the session did."""

    participant: str
    condition: str
    blocks: list[BlockOutcome] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    folder: Path | None = None


def device_kind(spec: str) -> str:
    """``ps4``, ``keyboard``, ``scripted`` or ``synthetic``; DeviceError for anything else."""
    kind = spec.partition(":")[0].strip().lower()
    if kind not in ("ps4", "keyboard", "scripted", "synthetic"):
        raise DeviceError(f"unknown device {spec!r}; valid: {', '.join(DEVICE_SPECS)}")
    return kind


def participant_seed(participant: str, override: int | None) -> int:
    """The session's base seed: ``--seed`` or a stable hash of the participant id."""
    return override if override is not None else zlib.crc32(participant.encode()) % 100_000


def git_commit() -> str | None:
    """The checkout's commit, if the package runs from a git work tree."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=Path(__file__).resolve().parent, capture_output=True,
            text=True, timeout=5, check=False,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


class Session:
    """One invocation of ``coadapt run``."""

    def __init__(self, opts: SessionOptions, terminal: Terminal | None = None) -> None:
        self.opts = opts
        self.term = terminal or Terminal()
        self.protocol_path = Path(opts.protocol_path) if opts.protocol_path else default_protocol_path()
        self.protocol: Protocol = load_protocol(self.protocol_path)
        if self.protocol.study is None:
            raise ProtocolError(f"{self.protocol_path}: has no study section; `coadapt run` needs one")
        self.study: StudyConfig = self.protocol.study
        self.pid = validate_participant_id(opts.participant, self.study.participant_id)
        self.kind = device_kind(opts.device)
        self.person = self.kind in PERSON_DEVICES
        self.show_display = self.person if opts.display is None else opts.display
        if self.kind == "keyboard" and not self.show_display:
            raise DeviceError("device 'keyboard' reads keys through the display window; drop --no-display")
        self.data = Path(opts.data)
        self.folder = participant_folder(self.data, self.pid)
        self.seed = participant_seed(self.pid, opts.seed)
        self.blocks = self._requested_blocks()
        self.answers = (
            load_answers(
                opts.answers, [self.study.pre_questionnaire.id, self.study.post_questionnaire.id, "consent"]
            )
            if opts.answers
            else None
        )
        self.registry = Registry(self.data)
        self.agent_dt = 1.0 / self.protocol.learning.agent_rate_hz
        self._loop = None

    @property
    def loop(self):
        """One control loop (plant) for the whole session: the display window shows it throughout."""
        if self._loop is None:
            from coadapt_study.loop import ControlLoop

            self._loop = ControlLoop(self.protocol)
        return self._loop

    # -- start-up checks (write nothing) ---------------------------------------------------------------
    def _requested_blocks(self) -> list[TaskBlock]:
        if self.opts.task is not None:
            return [self.study.block(self.opts.task)]
        return [b for b in self.study.blocks if not b.selected_only]

    def _existing_state(self) -> dict[int, str]:
        """Per requested task: 'none', 'partial' (human episodes, no test) or 'done' (test recorded)."""
        state = {b.task: "none" for b in self.blocks}
        if not (self.folder / MANIFEST_FILE).exists():
            return state
        from coadapt_study.recording.readers import read_episodes

        eps = read_episodes(self.folder)
        for b in self.blocks:
            rows = eps[eps["task"] == b.task]
            if (rows["phase"] == TEST).any():
                state[b.task] = "done"
            elif len(rows):
                state[b.task] = "partial"
        return state

    def _check_can_start(self, state: dict[int, str]) -> None:
        exists = (self.folder / MANIFEST_FILE).exists()
        if self.folder.exists() and not exists and any(self.folder.iterdir()):
            raise ParticipantError(f"{self.folder}: holds files but no {MANIFEST_FILE}; refusing to mix data")
        if self.opts.resume and not exists:
            raise ParticipantError(f"--resume: participant {self.pid} has no data in {self.data}")
        if not self.opts.resume:
            started = [t for t, s in state.items() if s != "none"]
            if started:
                raise ParticipantError(
                    f"participant {self.pid} already has data for task {started[0]} in {self.folder}; "
                    "use --resume to continue"
                )
        if not exists:
            choose_condition(self.registry, self.study.conditions, self.pid, self.study.assignment.seed)

    # -- the session -----------------------------------------------------------------------------------
    def run(self) -> SessionResult:
        """Run the requested part of the protocol (see the module docstring)."""
        state = self._existing_state()
        self._check_can_start(state)
        exists = (self.folder / MANIFEST_FILE).exists()
        todo = [b for b in self.blocks if state[b.task] != "done"]
        if exists and not todo and self._questionnaires_done():
            self.term.say(f"{self.pid}: everything requested is already recorded in {self.folder}")
            return SessionResult(
                self.pid, self._registered_condition(), skipped=[f"task {b.task}" for b in self.blocks]
            )
        with ExitStack() as stack:
            device = self._make_device()
            version = self.study.consent.version
            consented_before = exists and consent_recorded(self.folder, version)
            if not consented_before and not self._ask_consent(device):
                raise ConsentError(
                    f"consent (version {version}) not given by {self.pid}; nothing was recorded"
                )
            condition = assign_condition(
                self.registry, self.study.conditions, self.pid, self.study.assignment.seed
            )
            entry = self.registry.update(self.pid, status="in_progress", new_session=True)
            rec = ParticipantRecorder(self.data, self.pid, entry.sessions, condition.id)
            rec.create(self._manifest(condition), resume=exists)
            if not consented_before:
                rec.event("consent", **consent_event_fields(self.study.consent, True))
            result = SessionResult(self.pid, condition.id, folder=rec.folder)
            try:
                display = self._open_display(stack)
                device.open()
                stack.callback(device.close)
                self._questionnaire(rec, device, self.study.pre_questionnaire)
                self._training(rec, device, condition)
                for block in self.blocks:
                    if state[block.task] == "done":
                        result.skipped.append(f"task {block.task} (already completed)")
                    else:
                        result.blocks.append(self._block(rec, device, condition, block, display))
                    if block.questionnaire_after:
                        self._questionnaire(rec, device, self.study.questionnaire(block.questionnaire_after))
            except BaseException as exc:
                rec.event("session_interrupted", error=type(exc).__name__, message=str(exc)[:200])
                self.registry.update(self.pid, status="interrupted")
                raise
            complete = self._all_done(rec)
            self.registry.update(self.pid, status="completed" if complete else "in_progress")
            rec.finish("completed" if complete else "partial")
            return result

    def _registered_condition(self) -> str:
        entry = self.registry.get(self.pid)
        return entry.condition if entry else ""

    def _make_device(self) -> HumanDevice:
        if self.kind == "synthetic" and self.opts.resume and self._snapshot_path() is not None:
            return self._restore_device()
        return make_device(self.opts.device, self.protocol.human.device, tick_s=self.agent_dt)

    def _snapshot_path(self) -> Path | None:
        """The state file of the most recent checkpoint (any task), for restoring a synthetic participant."""
        models = self.folder / "models"
        if not models.is_dir():
            return None
        states = sorted(models.glob("task*_ep*.state.pkl"), key=lambda p: p.stat().st_mtime)
        return states[-1] if states else None

    def _restore_device(self) -> HumanDevice:
        state = load_state(self._snapshot_path())
        snap = (state or {}).get("device")
        if snap is None:
            return make_device(self.opts.device, self.protocol.human.device, tick_s=self.agent_dt)
        return pickle.loads(snap)  # restored closed (HumanDevice.__getstate__); the session opens it

    def _device_snapshot(self, device: HumanDevice) -> Callable[[], bytes] | None:
        if self.kind != "synthetic":
            return None
        return lambda: pickle.dumps(device, protocol=pickle.HIGHEST_PROTOCOL)

    def _manifest(self, condition: ConditionConfig) -> dict[str, Any]:
        return {
            "protocol": self.protocol.model_dump(mode="json"),
            "protocol_file": str(self.protocol_path),
            "protocol_sha256": protocol_hash(self.protocol_path),
            "package_version": __version__,
            "versions": software_versions(),
            "git_commit": git_commit(),
            "seeds": {"base": self.seed, **{f"task{b.task}": self.seed + b.task for b in self.study.blocks}},
            "device": self.opts.device,
            "condition_label": condition.label,
            "vibrotactile": condition.vibrotactile,
        }

    def _ask_consent(self, device: HumanDevice) -> bool:
        if self.answers is not None and "consent" in self.answers:
            given = str(self.answers["consent"].get("given", "")).strip().lower() in ("yes", "true", "1")
            self.term.say(f"consent (version {self.study.consent.version}) from the answers file: {given}")
            return given
        if self.kind == "synthetic":
            self.term.say(
                f"consent (version {self.study.consent.version}): the synthetic participant consents"
            )
            return True
        return request_consent(self.study.consent, self.term.ask, self.term.say)

    def _questionnaire(self, rec: ParticipantRecorder, device: HumanDevice, q: Questionnaire) -> None:
        answered = rec.answered(q.id)
        if all(item.id in answered for item in q.items):
            return
        rec.event("questionnaire_started", questionnaire=q.id)
        if self.answers is not None and q.id in self.answers:
            for item, value in answer_from_mapping(q, self.answers[q.id], answered):
                rec.answer(q.id, item, value)
        elif self.kind == "synthetic":
            given = device.answer(q)  # type: ignore[attr-defined]
            for item, value in answer_from_mapping(q, given, answered):
                rec.answer(q.id, item, value)
        else:
            ask_questionnaire(q, self.term.ask, self.term.say, lambda i, v: rec.answer(q.id, i, v), answered)
        rec.event("questionnaire_finished", questionnaire=q.id)

    def _questionnaires_done(self) -> bool:
        from coadapt_study.recording.readers import read_questionnaires

        answers = read_questionnaires(self.folder)
        needed = [self.study.pre_questionnaire] + [
            self.study.questionnaire(b.questionnaire_after) for b in self.blocks if b.questionnaire_after
        ]
        for q in needed:
            have = set(answers.loc[answers["questionnaire"] == q.id, "item"])
            if not all(i.id in have for i in q.items):
                return False
        return True

    def _training(self, rec: ParticipantRecorder, device: HumanDevice, condition: ConditionConfig) -> None:
        if any(e.get("event") == TRAINING_EVENT for e in read_events(rec.folder)):
            return
        tr = self.study.training
        self.term.say(tr.explanation.strip())
        if condition.vibrotactile:
            self.term.say("Feedback demonstration: the pad vibrates as it will for these force errors (N):")
            for err in tr.rumble_sweep_errors_n:
                level = vibrotactile_intensity(err, self.protocol.human.feedback)
                device.send_feedback(level)
                self.term.say(f"  error {err:+6.1f} N -> vibration {level:.2f}")
                if self.person:
                    time.sleep(tr.sweep_step_s)
            device.send_feedback(0.0)
        rec.event(TRAINING_EVENT, vibrotactile_demo=condition.vibrotactile)

    def _open_display(self, stack: ExitStack) -> Any:
        """The participant's window (or a headless one for ``--screenshot``), on the shared plant."""
        if not self.show_display and self.opts.screenshot is None:
            return None
        from coadapt_study.display import StudyDisplay

        dc = self.protocol.human.display
        display = StudyDisplay(
            self.loop.plant.model,
            dc.width,
            dc.height,
            headless=not self.show_display,
            render_scale=dc.render_scale,
        )
        stack.callback(display.close)
        return display

    def _display_state_fn(self, runner: BlockRunner, block: TaskBlock) -> Callable[[DisplayPercept], Any]:
        from coadapt_study.display.state import PROMPT_RUNNING, DisplayState

        name = f"Task {block.task}: {self.protocol.tasks.get(block.task).kind.replace('_', ' ')}"
        fmax = self.protocol.human.device.force_max_n

        def state(percept: DisplayPercept) -> DisplayState:
            return DisplayState(
                human_force_n=min(percept.human_force_n, fmax), force_max_n=fmax, dominance=percept.dominance,
                episode=runner.current_episode, episode_limit=block.max_episodes, task=name,
                prompt=PROMPT_RUNNING, contact=percept.contact,
            )  # fmt: skip

        return state

    def _learning_hook(self, display: Any, runner: BlockRunner, block: TaskBlock) -> Callable[[float], None]:
        from coadapt_study.display.state import PROMPT_LEARNING, DisplayState

        fmax = self.protocol.human.device.force_max_n

        def progress(p: float) -> None:
            display.pump()
            display.draw(
                self.loop.plant.data,
                DisplayState(
                    force_max_n=fmax, episode=runner.current_episode, episode_limit=block.max_episodes,
                    task=f"Task {block.task}", prompt=PROMPT_LEARNING, progress=p,
                ),
            )  # fmt: skip

        return progress

    def _block(
        self,
        rec: ParticipantRecorder,
        device: HumanDevice,
        condition: ConditionConfig,
        block: TaskBlock,
        display,
    ) -> BlockOutcome:
        self.term.say(f"Task {block.task}: at most {block.max_episodes} episodes")
        channel = HumanChannel(
            device, self.protocol.human.feedback, condition.vibrotactile, self.agent_dt, paced=self.person,
            display=display, plant=self.loop.plant if display is not None else None,
            draw_every=self.protocol.human.display.draw_every,
        )  # fmt: skip
        ckpt = rec.last_checkpoint(block.task)
        state = load_state(ckpt.state_path) if ckpt is not None else None
        shot = self.opts.screenshot

        def after_episode(ep: int) -> None:
            nonlocal shot
            if shot is not None and display is not None and display.frames_drawn:
                display.screenshot(shot)
                rec.event("screenshot_saved", path=str(shot))
                shot = None
                self.opts.screenshot = None

        runner = BlockRunner(
            self.protocol, block, rec, channel, self.seed + block.task, self.term.say,
            wait_to_start=self._wait_to_start(channel) if self.person else None,
            device_snapshot=self._device_snapshot(device), loop=self.loop, after_episode=after_episode,
        )  # fmt: skip
        if display is not None:
            channel.state_fn = self._display_state_fn(runner, block)
            runner.on_learning = self._learning_hook(display, runner, block)
        return runner.run(state)

    def _wait_to_start(self, channel: HumanChannel) -> Callable[[int, int], None]:
        def wait(task: int, episode: int) -> None:
            self.term.say(f"Task {task}, episode {episode}: press X (cross) to start")
            while True:
                cmd = channel.device.read()
                if cmd.confirm:
                    return
                time.sleep(self.agent_dt)

        return wait

    def _all_done(self, rec: ParticipantRecorder) -> bool:
        blocks = [b for b in self.study.blocks if not b.selected_only]
        return all(rec.completed_episodes(b.task, TEST) for b in blocks) and self._questionnaires_done()


def run_session(opts: SessionOptions, terminal: Terminal | None = None) -> SessionResult:
    """Validate everything, then run (see :class:`Session`)."""
    return Session(opts, terminal).run()


__all__ = ["SessionOptions", "SessionResult", "run_session"]
