"""One task block: co-adaptive PPO training one episode at a time, then the scored test episode.

Per episode (the recorder's resume rule, see :mod:`coadapt_study.recording.recorder`): the episode's
steps are buffered, then the policy checkpoint and the random state (with the synthetic participant's
state) are saved, each with its integrity record, and the ``episodes.csv`` row is written last, which
completes the episode. A crash loses at most the episode in flight; a resume reloads the last completed
episode's checkpoint and random state, checked against their records and read without pickle.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coadapt_study.errors import RecordingError
from coadapt_study.human.channel import HumanChannel
from coadapt_study.human.devices.base import snapshot_classes
from coadapt_study.learning.success import is_successful_test
from coadapt_study.learning.trace import EpisodeSummary, EpisodeTrace
from coadapt_study.loop import ControlLoop
from coadapt_study.ppo.evaluation import TestResult
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.study import TaskBlock
from coadapt_study.recording.integrity import verified_bytes
from coadapt_study.recording.readers import read_episodes
from coadapt_study.recording.recorder import ParticipantRecorder, utc_now_iso
from coadapt_study.recording.records import EpisodeRecord, Phase
from coadapt_study.recording.state_codec import class_table, decode_state

HUMAN, TEST, PROBE = Phase.HUMAN, Phase.TEST, Phase.PROBE


def state_classes() -> dict[str, type]:
    """The classes a checkpoint's state file may hold besides plain values: the reward normaliser's and
    those of a device snapshot (:func:`~coadapt_study.human.devices.base.snapshot_classes`)."""
    return class_table((*EpisodeTrainer.STATE_CLASSES, *snapshot_classes()))


@dataclass(frozen=True, slots=True)
class BlockOutcome:
    """What a block did: episodes trained, whether the participant ended early, the test result."""

    task: int
    episodes: int
    ended_early: bool
    test: TestResult | None


def episode_row(
    rec: ParticipantRecorder,
    task: int,
    phase: str,
    episode: int,
    s: EpisodeSummary,
    *,
    threshold: float,
    duration_s: float,
    ended_early: bool,
    started_at: str,
) -> EpisodeRecord:
    """The ``episodes.csv`` row of one episode."""
    return EpisodeRecord(
        **rec.episode_identity(task, phase, episode),
        steps=s.steps,
        episode_return=s.episode_return,
        **s.term_sums,
        dominance=s.dominance,
        force_mae_n=s.force_mae_n,
        force_mae_ratio=s.force_mae_ratio,
        success=is_successful_test(s.force_mae_ratio, threshold, s.diverged),
        stiffness_z_mean=s.stiffness_z_mean,
        f_ai_mean_n=s.f_ai_mean_n,
        f_human_mean_n=s.f_human_mean_n,
        duration_s=duration_s,
        ended_early=ended_early,
        started_at=started_at,
        ended_at=utc_now_iso(),
    )


def block_rows_at_most(max_episodes: int, probe: bool) -> int:
    """The ``episodes.csv`` rows a block may record: its human episodes, a probe test after each but the
    last when ``probe`` (see :class:`BlockRunner`), and the test episode."""
    return max_episodes + (max_episodes - 1 if probe else 0) + 1


def record_episode(
    rec: ParticipantRecorder, trace: EpisodeTrace, task: int, phase: str, episode: int
) -> None:
    """Buffer an episode's agent ticks in the recorder (written by ``end_episode``)."""
    for step in trace.step_records(rec.participant, rec.session, task, phase, episode):
        rec.add_step(step)


class BlockRunner:
    """Runs one task block for one participant."""

    def __init__(
        self,
        protocol: Protocol,
        block: TaskBlock,
        rec: ParticipantRecorder,
        channel: HumanChannel,
        seed: int,
        say: Callable[[str], None],
        *,
        wait_to_start: Callable[[int, int], None] | None = None,
        on_learning: Callable[[float], None] | None = None,
        device_snapshot: Callable[[], Any] | None = None,
        loop: ControlLoop | None = None,
        after_episode: Callable[[int], None] | None = None,
        probe: bool = False,
    ) -> None:
        """``probe``: after every human-phase episode but the block's last, run and record an autonomous
        probe test (phase ``probe``; in silico, for episodes-to-success): deterministic, on the test env,
        never trained on and never shown to the participant, so the training is the same with or without
        it. The block's last episode needs none: its probe would be the block's test episode itself."""
        self.protocol = protocol
        self.block = block
        self.task = block.task
        self.rec = rec
        self.channel = channel
        self.seed = seed
        self.say = say
        self.wait_to_start = wait_to_start
        self.on_learning = on_learning
        self.device_snapshot = device_snapshot
        self.loop = loop
        self.after_episode = after_episode
        self.probe = probe
        #: the episode in progress (1-based), for the display
        self.current_episode = 0
        self.threshold = protocol.learning.evaluation.success_threshold

    def run(self, restored_state: dict[str, Any] | None = None) -> BlockOutcome:
        """Train (resuming after the last completed episode if any), then run and record the test."""
        rec, task = self.rec, self.task
        done = rec.completed_episodes(task, HUMAN)
        ended_early = self._ended_early(done)
        ckpt = rec.last_checkpoint(task) if done else None
        trainer = EpisodeTrainer(
            self.protocol,
            task,
            self.seed,
            human=self.channel,
            model_path=ckpt.model_path if ckpt else None,
            loop=self.loop,
        )
        if ckpt is not None and restored_state is not None:
            trainer.set_rng_state(restored_state["rng"])
        trainer.update_progress = self.on_learning
        self.channel.begin_task(task)
        start = (max(done) + 1) if done else 1
        if done:
            rec.event("block_resumed", task=task, next_episode=start)
        else:
            rec.event("block_started", task=task, max_episodes=self.block.max_episodes)
        episodes = len(done)
        if done and not ended_early:
            self._probe_if_missing(trainer, max(done))
        for ep in range(start, self.block.max_episodes + 1):
            if ended_early:
                break
            if self.wait_to_start is not None:
                self.wait_to_start(task, ep)
            self.current_episode = ep
            started_at, t0 = utc_now_iso(), time.perf_counter()
            rec.event("episode_started", task=task, phase=HUMAN, episode=ep)
            pacing = self._pacing_counts()
            trained = trainer.train_episode()
            self._log_pacing(task, ep, pacing)
            events = self.channel.consume_events()
            ended_early = events.end_early
            record_episode(rec, trained.trace, task, HUMAN, ep)
            if trained.summary.diverged:
                rec.event("episode_diverged", task=task, phase=HUMAN, episode=ep, steps=trained.summary.steps)
            rec.save_model(task, ep, lambda path: trainer.save(path))
            state = {"rng": trainer.rng_state()}
            if self.device_snapshot is not None:
                state["device"] = self.device_snapshot()
            rec.save_state(task, ep, state, state_classes())
            row = episode_row(
                rec,
                task,
                HUMAN,
                ep,
                trained.summary,
                threshold=self.threshold,
                duration_s=time.perf_counter() - t0,
                ended_early=ended_early,
                started_at=started_at,
            )
            rec.end_episode(row)
            episodes = ep
            s = trained.summary
            self.say(
                f"  task {task} episode {ep}/{self.block.max_episodes}: force MAE {s.force_mae_n:5.1f} N "
                f"({100 * s.force_mae_ratio:4.1f} %), dominance {s.dominance:.2f}"
                + ("  [ended early by the participant]" if ended_early else "")
            )
            if ended_early:
                rec.event("ended_early", task=task, episode=ep)
            else:
                self._probe_if_missing(trainer, ep)
            if self.after_episode is not None:
                self.after_episode(ep)
        test = None
        if not rec.completed_episodes(task, TEST):
            test = self._test(trainer)
        rec.event("block_finished", task=task, episodes=episodes, ended_early=ended_early)
        return BlockOutcome(task, episodes, ended_early, test)

    def _probe_if_missing(self, trainer: EpisodeTrainer, episode: int) -> None:
        """The probe test after human episode ``episode`` (see ``probe`` in ``__init__``), unless it is the
        block's last episode or was recorded already (a resumed session re-runs a probe lost in a crash:
        the test is deterministic, so it gives what the lost one would have)."""
        if not self.probe or episode >= self.block.max_episodes:
            return
        if episode in self.rec.completed_episodes(self.task, PROBE):
            return
        self._record_test(trainer, PROBE, episode)

    def _pacing_counts(self) -> tuple[int, int, int, int]:
        ch = self.channel
        display = ch.display
        frames = (display.frames_drawn, display.frames_dropped) if display is not None else (0, 0)
        return ch.ticks, ch.overrun_ticks, *frames

    def _log_pacing(self, task: int, episode: int, before: tuple[int, int, int, int]) -> None:
        """A paced episode's timing in the events: ticks, late ticks, frames drawn and dropped."""
        if not self.channel.paced:
            return
        ticks, late, drawn, dropped = (a - b for a, b in zip(self._pacing_counts(), before, strict=True))
        self.rec.event(
            "pacing",
            task=task,
            episode=episode,
            ticks=ticks,
            late_ticks=late,
            late_fraction=late / ticks if ticks else 0.0,
            frames_drawn=drawn,
            frames_dropped=dropped,
        )

    def _ended_early(self, done: list[int]) -> bool:
        if not done:
            return False

        eps = read_episodes(self.rec.folder)
        rows = eps[(eps["task"] == self.task) & (eps["phase"] == HUMAN)]
        return bool(rows["ended_early"].astype(bool).any())

    def _record_test(self, trainer: EpisodeTrainer, phase: str, episode: int) -> TestResult:
        """Run the autonomous test episode and record it as (phase, episode): its steps and its row."""
        rec, task = self.rec, self.task
        started_at, t0 = utc_now_iso(), time.perf_counter()
        rec.event("episode_started", task=task, phase=phase, episode=episode)
        result = trainer.test()
        record_episode(rec, result.trace, task, phase, episode)
        row = episode_row(
            rec,
            task,
            phase,
            episode,
            result.summary,
            threshold=self.threshold,
            duration_s=time.perf_counter() - t0,
            ended_early=False,
            started_at=started_at,
        )
        rec.end_episode(row)
        return result

    def _test(self, trainer: EpisodeTrainer) -> TestResult:
        rec, task = self.rec, self.task
        result = self._record_test(trainer, TEST, 1)
        verdict = "SUCCESS" if result.success else "not yet successful"
        self.say(
            f"  task {task} test episode (robot alone): force MAE {result.mae_n:.2f} N = "
            f"{100 * result.ratio:.1f} % of the reference (threshold {100 * self.threshold:.0f} %): {verdict}"
        )
        rec.event("test_scored", task=task, mae_n=result.mae_n, ratio=result.ratio, success=result.success)
        return result


def load_state(path: Path | None) -> dict[str, Any] | None:
    """The random state saved beside a checkpoint (None if there is none), checked against its integrity
    record and decoded without pickle (:mod:`~coadapt_study.recording.state_codec`)."""
    if path is None:
        return None
    state = decode_state(verified_bytes(path), str(path), state_classes())
    if not isinstance(state, dict):
        raise RecordingError(f"{path}: holds a {type(state).__name__}, not a checkpoint state")
    return state
