"""``coadapt run``: one participant through the protocol (or one task block of it).

Order: consent ▶ pre-questionnaire ▶ training (task explanation, rumble demonstration) ▶ task blocks
(co-adaptive training within the episode limit, ended early on the participant's "end early", then a
scored autonomous test episode) ▶ the post-questionnaire after the block that names it ▶ done.

Start-up checks come first and write nothing: the protocol with its ``--set`` overrides
(:func:`~coadapt_study.study.startup.check_protocol`, the same check as ``coadapt protocol check``), the
seed, the participant id, the device spec, the state of existing data (a task that already has data is
refused unless ``resume``). No folder is created and nothing is recorded before consent is given for the
protocol's consent version.
The same loop serves a person (wall-clock paced, display on), the synthetic participant (as fast as
the CPU allows, answering the questionnaires itself) and the scripted device; only the device and the
pacing differ, and the session asks the device what it can do (its capabilities, declared on
:class:`~coadapt_study.human.devices.base.HumanDevice`) rather than reading its spec string.
"""

from __future__ import annotations

import subprocess
import zlib
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coadapt_study import __version__
from coadapt_study.display import StudyDisplay
from coadapt_study.display.state import running_state
from coadapt_study.errors import ConsentError, DeviceError, ParticipantError, RecordingError
from coadapt_study.human.channel import HumanChannel
from coadapt_study.human.device_registry import make_device
from coadapt_study.human.devices import HumanDevice
from coadapt_study.human.percept import DisplayPercept
from coadapt_study.loop import ControlLoop
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.protocol.study import ConditionConfig, StudyConfig, TaskBlock
from coadapt_study.recording.datapackage import software_versions
from coadapt_study.recording.recorder import (
    ParticipantRecorder,
    participant_folder,
)
from coadapt_study.recording.records import (
    MANIFEST_FILE,
)
from coadapt_study.seeds import SEED_MAX, SESSION_SEED_MAX
from coadapt_study.study.block import TEST, BlockOutcome, BlockRunner, load_state
from coadapt_study.study.pages.texts import block_page
from coadapt_study.study.participants import (
    Registry,
    assign_condition,
    reconcile_registry,
    validate_participant_id,
)
from coadapt_study.study.screens import TaskScreens, wait_for_confirm
from coadapt_study.study.session.checks import StartupChecks
from coadapt_study.study.session.consent import consent_event_fields, consent_recorded
from coadapt_study.study.session.lock import acquire_participant_lock, ensure_not_locked
from coadapt_study.study.session.pacing import REAL_TIME, Pacing
from coadapt_study.study.session.resume import ResumedDevice
from coadapt_study.study.session.startup import check_protocol
from coadapt_study.study.session.steps import ParticipantSteps
from coadapt_study.study.terminal import Terminal


@dataclass
class SessionOptions:
    """What ``coadapt run`` was asked to do."""

    participant: str
    task: int | None = None
    protocol_path: Path | None = None
    overrides: tuple[str, ...] = ()  # ``--set KEY=VALUE`` items (protocol/overrides.py)
    device: str = "synthetic"
    data: Path = Path("participants")
    resume: bool = False
    answers: Path | None = None
    display: bool | None = None  # None: on for a person's (paced) device, off for synthetic/scripted
    seed: int | None = None  # None: derived from the participant id (stable)
    screenshot: Path | None = None  # save one display frame (first episode) as PNG
    pacing: Pacing = REAL_TIME  # the clock a person's session keeps (accelerated in end-to-end tests)
    screenshot_dir: Path | None = None  # one PNG per distinct participant page and task screen
    rerun: bool = False  # stream the experimenter's live view to a spawned Rerun viewer
    rerun_save: Path | None = None  # record the live view to this .rrd file
    probe_tests: bool = False  # in silico: an autonomous probe test after every human episode (block.py)


@dataclass
class SessionResult:
    """What the session did."""

    participant: str
    condition: str
    blocks: list[BlockOutcome] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    folder: Path | None = None


def participant_seed(participant: str, override: int | None) -> int:
    """The session's base seed: ``--seed`` or a stable hash of the participant id."""
    return override if override is not None else zlib.crc32(participant.encode()) % 100_000


def git_commit() -> str | None:
    """The checkout's commit, if the package runs from a git work tree."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


class Session(StartupChecks, ParticipantSteps, ResumedDevice):
    """One invocation of ``coadapt run``: the order of the session and its recording. The checks before
    consent (:mod:`.checks`), consent, questionnaires and training (:mod:`.steps`) and the
    device of a resumed session (:mod:`.resume`) are mixed in from their own modules."""

    _display: Any = None  # the participant's window, once opened
    _flow: Any = None  # the participant pages in that window (study.pages.PageFlow)
    _shots: Any = None  # --screenshot-dir (study.pages.ScreenshotSink)
    _live: Any = None  # --rerun / --rerun-save (live.rerun_view.RerunView)
    _blocks_started = 0

    def __init__(self, opts: SessionOptions, terminal: Terminal | None = None) -> None:
        self.opts = opts
        self.term = terminal or Terminal()
        self.source = ProtocolSource.of(opts.protocol_path, opts.overrides)
        self.protocol_path = self.source.path
        checked = check_protocol(self.source)
        self.protocol: Protocol = checked.protocol
        self._loop: ControlLoop | None = checked.loop  # the start poses are solved on it
        self.study: StudyConfig = self.protocol.study
        self.pid = validate_participant_id(opts.participant, self.study.participant_id)
        self.tick_s = self.protocol.learning.tick_s
        #: The device of ``--device``, not yet opened (a resumed device that snapshots replaces it in run).
        self.device = make_device(opts.device, self.protocol.human.device, tick_s=self.tick_s)
        #: A person holds the device: paced at wall clock, window on, ✕ to start, pages answered by hand.
        self.person = self.device.paced
        self.show_display = self.person if opts.display is None else opts.display
        if self.device.needs_window and not self.show_display:
            raise DeviceError(
                f"device {opts.device!r} reads keys through the display window; drop --no-display"
            )
        self.data = Path(opts.data)
        if self.data.exists() and not self.data.is_dir():
            raise RecordingError(f"--data {self.data}: is a file, not a data folder")
        self.folder = participant_folder(self.data, self.pid)
        self.seed = participant_seed(self.pid, opts.seed)
        if not 0 <= self.seed <= SESSION_SEED_MAX:
            raise ParticipantError(
                f"--seed {self.seed}: must be within 0..{SESSION_SEED_MAX} (stable-baselines3 takes seeds "
                f"up to {SEED_MAX})"
            )
        self.blocks = self._requested_blocks()
        self.answers = self._load_answers(opts.answers) if opts.answers else None
        self._check_someone_answers()
        self._check_output_paths()
        self.registry = Registry(self.data)
        self._screenshot_saved = False

    @property
    def loop(self) -> ControlLoop:
        """One control loop (plant) for the whole session: the display window shows it throughout."""
        if self._loop is None:
            self._loop = ControlLoop(self.protocol)
        return self._loop

    # -- start-up checks (write nothing) ---------------------------------------------------------------
    def _requested_blocks(self) -> list[TaskBlock]:
        if self.opts.task is not None:
            return [self.study.block(self.opts.task)]
        return [b for b in self.study.blocks if not b.selected_only]

    # -- the session -----------------------------------------------------------------------------------
    def run(self) -> SessionResult:
        """Run the requested part of the protocol (see the module docstring), holding the participant's
        lock throughout: a second session of the same participant is refused at once.

        Everything that can be refused is refused before anything is written: a participant in a session
        right now, the state of their data, then the hardware (the window, then the device).
        """
        ensure_not_locked(self.data, self.pid)
        self._check_can_start(self._existing_state())
        with ExitStack() as stack:
            display = self._make_display(stack)
            device = self._make_device()
            device.open()
            stack.callback(device.close)
            lock = acquire_participant_lock(self.data, self.pid)
            stack.callback(lock.release)
            return self._run_locked(stack, display, device)

    def _run_locked(self, stack: ExitStack, display: Any, device: HumanDevice) -> SessionResult:
        reconcile_registry(self.registry)
        state = self._existing_state()
        self._check_can_start(state)
        exists = (self.folder / MANIFEST_FILE).exists()
        todo = [b for b in self.blocks if state[b.task] != "done"]
        if exists and not todo and self._questionnaires_done():
            self.term.say(f"{self.pid}: everything requested is already recorded in {self.folder}")
            return SessionResult(
                self.pid, self._registered_condition(), skipped=[f"task {b.task}" for b in self.blocks]
            )
        entry = self.registry.get(self.pid)
        if entry is not None and entry.status == "in_progress":
            # we hold the participant's lock, so the session that left this status is no longer running
            self.registry.update(self.pid, status="interrupted")
        version = self.study.consent.version
        consented_before = exists and consent_recorded(self.folder, version)
        if not consented_before and not self._ask_consent(device, stack):
            raise ConsentError(f"consent (version {version}) not given by {self.pid}; nothing was recorded")
        if not exists and not self._screening_passed(device):
            return SessionResult(self.pid, "", skipped=["the session (screened out before assignment)"])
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
            self._open_live_view(stack)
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
            self._mark_interrupted(rec, exc)
            raise
        complete = self._all_done(rec)
        self.registry.update(self.pid, status="completed" if complete else "in_progress")
        rec.finish("completed" if complete else "partial", manifest_fields=self._manifest_at_end(rec))
        return result

    def _screening_passed(self, device: HumanDevice) -> bool:
        """An inclusion check after consent and before the condition is assigned (a participant who fails
        it ends here, unassigned). A local session has none; the browser's pad check overrides it."""
        return True

    def _manifest_at_end(self, rec: ParticipantRecorder) -> dict[str, Any]:
        """Fields the finished session adds to the manifest (a web session: its latency quantiles)."""
        return {}

    def _mark_interrupted(self, rec: ParticipantRecorder, exc: BaseException) -> None:
        """Log the interruption and mark the registry ``interrupted``; a failure of either (e.g. the disk is
        full) is told on the terminal and never replaces ``exc``, the error that stopped the session."""
        try:
            rec.event("session_interrupted", error=type(exc).__name__, message=str(exc)[:200])
        except Exception as secondary:  # reported; the original error propagates
            self.term.say(f"warning: could not log the interruption in events.jsonl: {secondary}")
        try:
            self.registry.update(self.pid, status="interrupted")
        except Exception as secondary:  # reported; the original error propagates
            self.term.say(
                f"warning: could not mark {self.pid} interrupted in the registry ({secondary}); "
                "the next session of this participant does it"
            )

    def _registered_condition(self) -> str:
        entry = self.registry.get(self.pid)
        return entry.condition if entry else ""

    def _manifest(self, condition: ConditionConfig) -> dict[str, Any]:
        return {
            "protocol": self.protocol.model_dump(mode="json"),
            "protocol_file": str(self.protocol_path),
            "protocol_overrides": self.source.override_texts,
            "protocol_sha256": self.source.sha256(),
            "package_version": __version__,
            "versions": software_versions(),
            "git_commit": git_commit(),
            "seeds": {"base": self.seed, **{f"task{b.task}": self.seed for b in self.study.blocks}},
            "device": self.opts.device,
            "transport": "local",  # how the session reaches the participant (a web session: "web")
            "condition_label": condition.label,
            "vibrotactile": condition.vibrotactile,
        }

    def _open_live_view(self, stack: ExitStack) -> None:
        """After consent (it records the session): the experimenter's live view (``--rerun``)."""
        if self._live is None and (self.opts.rerun or self.opts.rerun_save is not None):
            # imports the Rerun SDK: a session without --rerun never loads it
            from coadapt_study.live.rerun_view import RerunView

            self._live = RerunView(
                f"{self.pid} ({self.opts.device})",
                spawn=self.opts.rerun,
                save=self.opts.rerun_save,
                success_threshold=self.protocol.learning.evaluation.success_threshold,
                agent_rate_hz=self.protocol.learning.agent_rate_hz,
                plant=self.loop.plant,
            )
            stack.callback(self._live.close)

    def _make_display(self, stack: ExitStack) -> Any:
        """The participant's window (or a headless one for ``--screenshot``), on the shared plant."""
        if self._display is not None:
            return self._display
        if not self.show_display and self.opts.screenshot is None and self.opts.screenshot_dir is None:
            return None

        dc = self.protocol.human.display
        display = StudyDisplay(
            self.loop.plant.model,
            dc.width,
            dc.height,
            headless=not self.show_display,
            render_scale=dc.render_scale,
            threaded=self.person,  # a paced session never waits for a frame (drops frames, not ticks)
        )
        stack.callback(display.close)
        self._display = display
        return display

    def _display_state_fn(
        self, runner: BlockRunner, block: TaskBlock, display: Any, screens: TaskScreens
    ) -> Callable[[DisplayPercept], Any]:
        # --screenshot: the task screen half-way through the first episode, saved by the drawing thread
        shot_step = round(0.5 * self.protocol.tasks.get(block.task).duration_s / self.tick_s)

        def state(percept: DisplayPercept) -> Any:
            shot = self.opts.screenshot
            if shot is not None and percept.step == shot_step and not display.screenshots_saved:
                display.request_screenshot(shot)
            return screens.running(percept, runner.current_episode)

        return state

    def _learning_hook(
        self, display: Any, runner: BlockRunner, screens: TaskScreens
    ) -> Callable[[float], None]:
        def progress(p: float) -> None:
            display.pump()
            display.draw(self.loop.plant.data, screens.learning(p, runner.current_episode))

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
        self._blocks_started += 1
        if self._flow is not None:
            kind = self.protocol.tasks.get(block.task).kind.replace("_", " ")
            self._flow.info(block_page(block.task, kind, block.max_episodes, first=self._blocks_started == 1))
        screens = TaskScreens.for_block(self.protocol, block.task, block.max_episodes)
        channel = HumanChannel(
            device,
            self.protocol.human.feedback,
            condition.vibrotactile,
            self.tick_s,
            paced=self.person,
            display=display,
            plant=self.loop.plant if display is not None else None,
            draw_every=self.protocol.human.display.draw_every,
            state_fn=running_state,
            clock=self.opts.pacing.clock,
            sleep=self.opts.pacing.sleep,
        )
        ckpt = rec.last_checkpoint(block.task)
        state = load_state(ckpt.state_path) if ckpt is not None else None

        def after_episode(ep: int) -> None:
            shot = self.opts.screenshot
            if shot is not None and not self._screenshot_saved and display is not None:
                if display.threaded:
                    display.wait_for_frame()  # between episodes: the loop may wait for the drawing thread
                if shot in display.screenshots_saved:
                    rec.event("screenshot_saved", path=str(shot))
                    self._screenshot_saved = True

        runner = BlockRunner(
            self.protocol,
            block,
            rec,
            channel,
            self.seed,
            self.term.say,  # paired with baseline seed
            wait_to_start=self._wait_to_start(channel, screens) if self.person else None,
            device_snapshot=device.snapshot if device.snapshots else None,
            loop=self.loop,
            after_episode=after_episode,
            probe=self.opts.probe_tests,
        )
        if display is not None:
            channel.state_fn = self._display_state_fn(runner, block, display, screens)
            runner.on_learning = self._learning_hook(display, runner, screens)
        channel.on_tick = self._tick_hook(runner, block, display)
        outcome = runner.run(state)
        if self._live is not None and outcome.test is not None:
            self._live.marker(
                f"task {block.task} {TEST} episode (robot alone): force MAE {outcome.test.mae_n:.2f} N, "
                + ("success" if outcome.test.success else "no success")
            )
        return outcome

    def _tick_hook(self, runner: BlockRunner, block: TaskBlock, display: Any) -> Callable[[Any], None] | None:
        """Per agent tick: the Rerun view (an episode marker at its first tick) and, with
        ``--screenshot-dir``, the task screen once, half-way through the block's first episode."""
        live, shots = self._live, self._screenshots()
        if live is None and (shots is None or display is None):
            return None
        steps = round(self.protocol.tasks.get(block.task).duration_s * self.protocol.learning.agent_rate_hz)
        every = self.protocol.human.display.draw_every
        shot_step = steps // 2 - (steps // 2) % every

        def on_tick(info: Any) -> None:
            step = int(info["step"])
            if live is not None:
                if step == 0:
                    ep = runner.current_episode
                    live.marker(f"task {block.task} human episode {ep} of {block.max_episodes}", ep)
                live.log_tick(info)
            if shots is not None and display is not None and step == shot_step:
                shots.request(display, f"task{block.task}")  # saved by the drawing thread: no wait

        return on_tick

    def _wait_to_start(self, channel: HumanChannel, screens: TaskScreens) -> Callable[[int, int], None]:
        def wait(task: int, episode: int) -> None:
            self.term.say(f"Task {task}, episode {episode}: press X (cross) to start")
            shots = self._screenshots()
            on_frame = None if shots is None else (lambda display: shots.take(display, f"task{task}_start"))
            wait_for_confirm(
                channel.device,
                lambda force: screens.start(force, episode),
                tick_s=self.tick_s,
                sleep=self.opts.pacing.sleep,
                display=channel.display,
                plant=self.loop.plant,
                on_frame=on_frame,
            )

        return wait

    def _all_done(self, rec: ParticipantRecorder) -> bool:
        blocks = [b for b in self.study.blocks if not b.selected_only]
        return all(rec.completed_episodes(b.task, TEST) for b in blocks) and self._questionnaires_done()


def run_session(opts: SessionOptions, terminal: Terminal | None = None) -> SessionResult:
    """Validate everything, then run (see :class:`Session`)."""
    return Session(opts, terminal).run()


__all__ = ["SessionOptions", "SessionResult", "run_session"]
