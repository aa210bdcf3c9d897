"""A synthetic cohort written as real study files, for the analysis tests and ``coadapt bench analyze``.

The files are written by the recorder itself (:class:`~coadapt_study.recording.recorder.ParticipantRecorder`
for the participant folders, :class:`~coadapt_study.study.participants.Registry` for
``participants.csv``, the recorder's row and Parquet writers for the run folders), and the cohort is
built from the shipped protocol (``protocols/coadaptation.yaml``): its reference forces, agent rate and
task durations, success threshold, conditions, questionnaire items, feedback law, action ranges and
baseline episode counts. So a cohort's files have the layout of a real session's (a test checks
this against a short real synthetic session); only the numbers are invented.

The numbers are random but shaped like the study's: the human's share of the press force shrinking over
the episodes (so dominance C rises towards 1, with an early dip in task 3), the force error shrinking as
the policy improves, test errors that depend on a per-person "teaching skill" and task difficulty (all
pass task 1, weaker participants fail later tasks), participants with vibrotactile feedback adapting
somewhat faster, PPO-only baselines needing hundreds of episodes, and a retrain of the worst failing
participant from task 2 on. The learning columns (``obs_*``, ``q_*``, ``qd_*``) have a real session's
widths but hold zeros (the analysis does not read them); ``action_*`` hold the normalised press and
stiffness. The reward columns are the table's terms (:mod:`coadapt_study.reward_terms`), each its
``fake_weight`` times one caricature of a tick's reward (in the run curves, of the episode's mean tick
reward), so a new term appears here without a change. No checkpoints are written (``models/`` stays
empty).

Nothing here imports the simulator; the physics is a caricature, not a model.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np

from coadapt_study import __version__
from coadapt_study.human.feedback import RunningDominance, dominance_score, vibrotactile_intensity_array
from coadapt_study.learning.actions import ActionMap
from coadapt_study.learning.observation import observation_dim
from coadapt_study.learning.success import episodes_to_first_success, episodes_to_sustained_success
from coadapt_study.protocol.loader import default_protocol_path, load_protocol, protocol_hash
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.study import ChoiceItem, LikertItem, Questionnaire
from coadapt_study.recording.atomic import atomic_write_bytes, atomic_write_text
from coadapt_study.recording.datapackage import software_versions
from coadapt_study.recording.recorder import ParticipantRecorder, csv_line, steps_parquet_bytes
from coadapt_study.recording.records import (
    RUN_CURVE_COLUMNS,
    RUN_CURVE_FILE,
    RUN_SUMMARY_FILE,
    RUN_SUMMARY_KEYS,
    RUN_TRACE_FILE,
    EpisodeRecord,
    Phase,
    StepRecord,
)
from coadapt_study.reward_terms import REWARD_TERMS as REWARD_TERM_TABLE
from coadapt_study.study.participants import Registry, RegistryEntry

RETRAIN_SEED = 0
#: Probability of agreeing (Likert 4-5) with the items of a questionnaire group; others: DEFAULT_AGREE.
GROUP_AGREE = {"feedback": 0.8, "adaptation": 0.9, "agency_trust": 0.6, "difficulty": 0.5}
DEFAULT_AGREE = 0.7
#: Items of the "feedback" group asked in a condition without vibration are answered near neutral.
NO_VIBRATION_AGREE = 0.2
SKIP_OPTIONAL = 0.3  # probability that an optional item is left empty
_COMMENTS = (
    "The vibration made it easy to find the right force.",
    "Task 2 was harder because the robot was moving.",
    "I stopped pushing once the score was high.",
)


@dataclass(frozen=True, slots=True)
class FakeCohort:
    """Where the generated files are."""

    data: Path  # participants/
    baseline: Path  # runs/
    participants: list[str]
    tasks: int
    episodes: int | None  # human-phase episode limit per task (None: the protocol's)
    files: int  # files under the root after writing


def cohort_protocol(
    tasks: int = 3, episodes: int | None = None, path: Path | None = None
) -> tuple[Protocol, dict[str, Any]]:
    """The shipped protocol (or ``path``) and its manifest dump, restricted to the blocks of tasks
    ``1..tasks`` (the post-questionnaire after the last block kept) and, if ``episodes`` is given, with
    that human-episode limit in every block."""
    path = Path(path) if path is not None else default_protocol_path()
    protocol = load_protocol(path)
    dump = protocol.model_dump(mode="json")
    blocks = [b for b in dump["study"]["blocks"] if b["task"] <= tasks]
    if episodes is not None:
        for b in blocks:
            b["max_episodes"] = episodes
    post = dump["study"]["post_questionnaire"]["id"]
    if blocks and not any(b.get("questionnaire_after") == post for b in blocks):
        blocks[-1]["questionnaire_after"] = post  # the post-questionnaire follows the last block kept
    dump["study"]["blocks"] = blocks
    return protocol, dump


def generate_cohort(
    root: Path,
    participants: int = 10,
    tasks: int = 3,
    episodes: int | None = None,
    seed: int = 0,
    *,
    steps: int | None = None,
    baseline_seeds: int = 3,
    baseline_episodes: int | None = None,
    end_early: bool = True,
    retrain: bool = True,
) -> FakeCohort:
    """Write ``root/participants/`` and ``root/runs/``; returns their paths and the file count.

    ``episodes`` is each task's human-phase limit (default: the protocol's block limits); with
    ``end_early`` some participants stop sooner. ``steps`` overrides the agent ticks per episode (default:
    the task's ``duration_s`` at ``agent_rate_hz``); ``baseline_episodes`` the protocol's PPO-only
    episodes per task.
    """
    rng = np.random.default_rng(seed)
    root = Path(root)
    data, runs = root / "participants", root / "runs"
    data.mkdir(parents=True, exist_ok=True)
    runs.mkdir(parents=True, exist_ok=True)
    protocol, dump = cohort_protocol(tasks, episodes)
    limits = {b["task"]: b["max_episodes"] for b in dump["study"]["blocks"]}
    fake = _Fake(protocol, steps)
    conditions = protocol.study.conditions
    width = max(2, len(str(participants)))
    ids = [f"P{i + 1:0{width}d}" for i in range(participants)]
    t0 = datetime(2025, 3, 1, 9, 0, tzinfo=UTC)
    registry = Registry(data)
    failing: dict[int, list] = {t: [] for t in range(1, tasks + 1)}
    path = default_protocol_path()

    for i, pid in enumerate(ids):
        cond = conditions[i % len(conditions)]
        skill = float(rng.uniform(0.05, 1.0))
        started = t0 + timedelta(days=i)
        rec = ParticipantRecorder(data, pid, 1, cond.id)
        rec.create(
            {
                "protocol": dump,
                "protocol_file": str(path),
                "protocol_overrides": [],
                "protocol_sha256": protocol_hash(path),
                "package_version": __version__,
                "versions": software_versions(),
                "git_commit": None,
                "seeds": {"base": seed * 1000 + i, **{f"task{t}": seed * 1000 + i for t in limits}},
                "device": "synthetic",
                "transport": "local",
                "condition_label": cond.label,
                "vibrotactile": cond.vibrotactile,
                "started_at": started.isoformat(),
            }
        )
        _answer(rng, rec, protocol.study.pre_questionnaire, cond.vibrotactile)
        for task in range(1, tasks + 1):
            rows = fake.participant_task(
                rng, rec, cond.vibrotactile, skill, task, limits[task], end_early, started
            )
            test = rows[-1]
            if not test.success:
                human = [r for r in rows if r.phase == Phase.HUMAN]
                failing[task].append((test.force_mae_ratio, pid, len(human), human[-1].episode_return))
        _answer(rng, rec, protocol.study.post_questionnaire, cond.vibrotactile)
        rec.finish("completed")
        registry.upsert(
            RegistryEntry(pid, cond.id, "completed", 1, (started + timedelta(hours=2)).isoformat())
        )

    baseline = protocol.learning.baseline.episodes
    for task in range(1, tasks + 1):
        n_b = baseline_episodes or baseline[task]
        for s in range(baseline_seeds):
            fake.run(rng, runs / f"T{task}-s{s}", "baseline", task, s, n_b, prior=0, start_return=None)
        plan = next((r for r in protocol.study.retrain if r.task == task), None)
        if retrain and plan is not None and failing[task]:
            _, pid, prior, last_return = max(failing[task], key=lambda f: f[0])
            folder = data / pid / "retrain" / f"task{task}" / f"s{RETRAIN_SEED}"
            fake.run(
                rng,
                folder,
                "retrain",
                task,
                RETRAIN_SEED,
                plan.episodes,
                prior=prior,
                start_return=last_return,
            )
    files = sum(1 for f in root.rglob("*") if f.is_file())
    return FakeCohort(data=data, baseline=runs, participants=ids, tasks=tasks, episodes=episodes, files=files)


class _Fake:
    """The caricature of a task's episodes, scaled by the protocol's numbers."""

    def __init__(self, protocol: Protocol, steps: int | None) -> None:
        self.p = protocol
        self.steps = steps
        self.rate_hz = protocol.learning.agent_rate_hz
        self.running_dominance = RunningDominance.from_config(
            protocol.human.feedback, protocol.learning.tick_s
        )
        self.threshold = protocol.learning.evaluation.success_threshold
        self.sustain_tests = protocol.learning.evaluation.sustain_tests
        self.test_every = protocol.learning.evaluation.test_every_episodes
        st = protocol.controller.stiffness
        self.maps = {
            t: ActionMap(t, protocol.learning.actions, protocol.tasks, (st.x, st.y)) for t in (1, 2, 3)
        }
        self.joints = len(protocol.robot.torque_limits_nm)

    def ticks(self, task: int) -> int:
        if self.steps is not None:
            return self.steps
        return round(self.p.tasks.get(task).duration_s * self.rate_hz)

    def ref_n(self, task: int) -> float:
        return float(self.p.tasks.get(task).reference_force_n)

    # --- one participant's task block -------------------------------------------------------------
    def participant_task(
        self, rng, rec, vibrotactile: bool, skill: float, task: int, episodes: int, end_early: bool, started
    ) -> list[EpisodeRecord]:
        difficulty = 1.0 + 0.5 * (task - 1)
        speed = 0.8 if vibrotactile else 1.0
        tau = max(0.8, episodes * (0.10 + 0.22 * (1 - skill)) * np.sqrt(difficulty) * speed)
        n_human = episodes
        if end_early and episodes > 3 and rng.random() < 0.4:
            n_human = int(rng.integers(max(2, int(0.6 * episodes)), episodes))
        test_ratio = 0.03 + 0.09 * (1 - skill) * difficulty + abs(rng.normal(0, 0.01))
        k = self.p.learning.actions.stiffness_z
        k_final = rng.normal(k.low + 0.53 * (k.high - k.low) - 2.0 * (task - 1), 1.6)
        h_base = float(np.clip(0.75 - 0.2 * skill + rng.normal(0, 0.05), 0.3, 0.9))
        rows, clock = [], started + timedelta(minutes=10 * task)
        for ep in range(1, n_human + 2):
            phase = Phase.HUMAN if ep <= n_human else Phase.TEST
            episode = 1 if phase == Phase.TEST else ep
            p = 1 - np.exp(-min(ep, n_human) / tau)
            if phase == Phase.HUMAN:
                share = h_base * (1 - p) + 0.03
                if task >= 3:  # the paper's fig. 11: C first dips, then rises
                    centre, width = 1 + 0.15 * episodes, max(1.2, 0.1 * episodes)
                    share += 0.3 * np.exp(-(((ep - centre) / width) ** 2))
                ratio = test_ratio + 0.45 * (1 - p) + abs(rng.normal(0, 0.01))
            else:
                share, ratio = 0.0, test_ratio
            stiffness = k_final + (k.low + 0.1 * (k.high - k.low) - k_final) * (1 - p)
            tick = self.episode_ticks(
                rng, task, phase, ratio, float(np.clip(share, 0, 0.95)), stiffness, vibrotactile
            )
            for record in self.step_records(tick, rec.participant, rec.session, task, phase, episode):
                rec.add_step(record)
            row = self.episode_record(
                tick,
                rec,
                task,
                phase,
                episode,
                clock,
                ended_early=phase == Phase.HUMAN and ep == n_human and n_human < episodes,
            )
            rec.end_episode(row)
            rows.append(row)
            clock += timedelta(seconds=len(tick["t_s"]) / self.rate_hz + 8)
        return rows

    def episode_ticks(self, rng, task, phase, ratio, share, stiffness, vibrotactile) -> dict[str, np.ndarray]:
        """Every scalar tick field of one episode (StepRecord names) as arrays."""
        steps, ref = self.ticks(task), self.ref_n(task)
        t = np.arange(1, steps + 1) / self.rate_hz
        f_ref = np.full(steps, ref)
        transient = ref * np.exp(-t / 0.15)
        shape = rng.choice([-1.0, 1.0]) * 0.6 + _ar_noise(rng, steps, 0.9)
        if task >= 2:
            shape += (0.8 if task == 2 else 1.0) * np.sin(2 * np.pi * t / 2.5 + rng.uniform(0, np.pi))
        target = max(ratio * ref - transient.mean(), 0.05)
        shape *= target / max(np.abs(shape).mean(), 1e-9)
        f_meas = np.maximum(f_ref - (transient + shape), 0.0)
        error = f_ref - f_meas
        press = f_meas + 0.2 * ref + 0.3 * _ar_noise(rng, steps, 0.95)
        f_human = (
            np.maximum(share * press + share * 1.5 * _ar_noise(rng, steps, 0.9), 0.0)
            if share > 0
            else np.zeros(steps)
        )
        f_ai = np.maximum(press - f_human, 0.0)
        dom_run = self.running_dominance.series(f_ai, f_human)
        rumble = (
            vibrotactile_intensity_array(error, self.p.human.feedback)
            if vibrotactile and phase == Phase.HUMAN
            else np.zeros(steps)
        )
        angle = 2 * np.pi * t / 5.0
        x0, y0 = self.p.tasks.get(task).start_xy_m
        x = x0 + (0.1 * np.cos(angle) if task >= 3 else 0.0) * np.ones(steps)
        y = y0 + (0.15 * np.sin(angle) if task == 2 else 0.1 * np.sin(angle) if task >= 3 else 0.0) * np.ones(
            steps
        )
        # each reward term a share (the table's fake weight) of one caricature of a tick's reward, which
        # is highest where the force error is small (1.5 at zero error, near 0 beyond 20 % of the reference)
        shape = 1.5 * np.exp(-((error / (0.1 * ref)) ** 2))
        terms = {t.name: t.fake_weight * shape for t in REWARD_TERM_TABLE}
        st = self.p.controller.stiffness
        xy = self.p.learning.actions.stiffness_xy
        k_xy = xy.low + 0.3 * (xy.high - xy.low) + rng.normal(0, 2, steps) if task >= 3 else None
        lateral = task >= 3
        return {
            "t_s": t,
            "f_ai_n": f_ai,
            "f_human_n": f_human,
            "f_press_n": f_ai + f_human,
            "f_cmd_z_n": -(f_ai + f_human) - 0.03 * ref,
            "f_meas_n": f_meas,
            "f_ref_n": f_ref,
            "force_error_n": error,
            "stiffness_z": stiffness + rng.normal(0, 0.5, steps),
            "stiffness_x": k_xy if lateral else np.full(steps, st.x),
            "stiffness_y": k_xy if lateral else np.full(steps, st.y),
            "f_ai_x_n": rng.normal(0, 1.0, steps) if lateral else np.zeros(steps),
            "f_ai_y_n": rng.normal(0, 1.0, steps) if lateral else np.zeros(steps),
            "rumble": rumble,
            "dominance_running": dom_run,
            "reward": sum(terms.values()),
            **terms,
            "tool_x_m": x,
            "tool_y_m": y,
            "tool_z_m": self.p.scene.surface.height_m - f_meas / 2.0e4,
            "contact": f_meas > 0.5,
        }

    def step_records(self, tick: dict, who: str, session: int, task: int, phase: str, episode: int):
        """The episode's StepRecords: the scalar ticks, the normalised action, zero obs and joints."""
        amap = self.maps[task]
        k = self.p.learning.actions.stiffness_z
        obs = (0.0,) * observation_dim(amap.dim)
        joints = (0.0,) * self.joints
        scalars = list(tick)
        columns = [tick[name].tolist() for name in scalars]
        for i, values in enumerate(zip(*columns, strict=True)):
            fields = dict(zip(scalars, values, strict=True))
            action = np.zeros(amap.dim)
            action[amap.press_index] = amap.normalised_press(fields["f_ai_n"])
            action[-1] = 2.0 * (fields["stiffness_z"] - k.low) / (k.high - k.low) - 1.0
            executed = action.copy()
            executed[amap.press_index] = amap.normalised_press(fields["f_press_n"])
            yield StepRecord(
                participant=who,
                session=session,
                task=task,
                phase=phase,
                episode=episode,
                step=i,
                **fields,
                obs=obs,
                action_ai=tuple(action),
                action_exec=tuple(np.clip(executed, -1.0, 1.0)),
                q=joints,
                qd=joints,
            )

    def episode_record(
        self, tick: dict, rec, task: int, phase: str, episode: int, clock: datetime, *, ended_early: bool
    ) -> EpisodeRecord:
        steps = len(tick["t_s"])
        mae = float(np.mean(np.abs(tick["force_error_n"])))
        ratio = mae / float(np.mean(tick["f_ref_n"]))
        return EpisodeRecord(
            **rec.episode_identity(task, phase, episode),
            steps=steps,
            episode_return=float(tick["reward"].sum()),
            **{t.name: float(tick[t.name].sum()) for t in REWARD_TERM_TABLE},
            dominance=dominance_score(tick["f_ai_n"], tick["f_human_n"]),
            force_mae_n=mae,
            force_mae_ratio=ratio,
            success=bool(ratio <= self.threshold),
            stiffness_z_mean=float(tick["stiffness_z"].mean()),
            f_ai_mean_n=float(tick["f_ai_n"].mean()),
            f_human_mean_n=float(tick["f_human_n"].mean()),
            duration_s=steps / self.rate_hz + 0.3,
            ended_early=ended_early,
            started_at=clock.isoformat(),
            ended_at=(clock + timedelta(seconds=steps / self.rate_hz)).isoformat(),
        )

    # --- autonomous runs ------------------------------------------------------------------------------
    def run(self, rng, folder: Path, kind: str, task: int, seed: int, n: int, prior: int, start_return):
        """A run folder as ``learning.baseline.run_autonomous`` writes it (without ``model.zip``)."""
        folder.mkdir(parents=True, exist_ok=True)
        steps, ref = self.ticks(task), self.ref_n(task)
        ep = np.arange(1, n + 1, dtype=float)
        tau = n / (4.0 if kind == "baseline" else 3.0)
        r_max = 0.85 * steps * 1.5
        if start_return is None:
            ret = r_max * (1 - np.exp(-ep / tau)) - 0.3 * steps * np.exp(-ep / (tau / 3))
        else:
            ret = start_return + (r_max - start_return) * (1 - np.exp(-ep / tau))
        ret = ret + rng.normal(0, 0.04 * steps, n)
        final_ratio = (0.035 if kind == "baseline" else 0.03) + 0.005 * (task - 1) + abs(rng.normal(0, 0.003))
        start_ratio = 0.6 if kind == "baseline" else 0.2
        k = self.p.learning.actions.stiffness_z
        k_run = k.low + 0.12 * (k.high - k.low) + 10 * (task - 1)
        stiffness = k_run + rng.normal(0, 1.0, n) + 5 * np.exp(-ep / tau)
        f_ai = ref + 0.2 * ref + rng.normal(0, 0.3, n)
        ratio = (
            final_ratio
            + (start_ratio - final_ratio) * np.exp(-ep / (tau / 1.5))
            + np.abs(rng.normal(0, 0.01, n))
        )
        tests = (ep % self.test_every == 0) | (ep == n)
        lines = [csv_line(RUN_CURVE_COLUMNS)]
        for j in range(n):
            row = {
                "episode": int(ep[j]),
                "return": float(ret[j]),
                **{t.name: float(ret[j] / steps * t.fake_weight) for t in REWARD_TERM_TABLE},
                "stiffness_z_mean": float(stiffness[j]),
                "f_ai_mean_n": float(f_ai[j]),
                "test_mae_n": float(ratio[j] * ref) if tests[j] else "",
                "test_mae_ratio": float(ratio[j]) if tests[j] else "",
                "success": bool(ratio[j] <= self.threshold) if tests[j] else "",
            }
            lines.append(csv_line([row[c] for c in RUN_CURVE_COLUMNS]))
        # the rows of run_autonomous's per-episode appends, written at once (one fsync, not one per row)
        atomic_write_text(folder / RUN_CURVE_FILE, "\n".join(lines) + "\n")
        test_eps, test_ok = ep[tests], (ratio <= self.threshold)[tests]
        passes = [(int(e), bool(ok)) for e, ok in zip(test_eps, test_ok, strict=True)]
        first, sustained = (
            episodes_to_first_success(passes),
            episodes_to_sustained_success(passes, self.sustain_tests),
        )
        tick = self.episode_ticks(
            rng, task, Phase.TEST, final_ratio, 0.0, 95.0 if kind == "retrain" else k_run, False
        )
        records = list(self.step_records(tick, kind, 1, task, Phase.TEST, n))
        atomic_write_bytes(folder / RUN_TRACE_FILE, steps_parquet_bytes(records))
        mae = float(np.mean(np.abs(tick["force_error_n"])))
        summary = {
            "kind": kind,
            "task": task,
            "seed": seed,
            "episodes": n,
            "episodes_to_first_success": first,
            "episodes_to_sustained_success": sustained,
            "sustain_tests": self.sustain_tests,
            "prior_episodes": prior,
            "total_episodes_to_first_success": prior + first if first is not None else None,
            "total_episodes_to_sustained_success": prior + sustained if sustained is not None else None,
            "final_test_mae_n": mae,
            "final_test_mae_ratio": mae / ref,
            "final_success": bool(mae / ref <= self.threshold),
            "stiffness_z_final": float(np.mean(tick["stiffness_z"])),
            "f_ai_final_n": float(np.mean(tick["f_ai_n"])),
        }
        assert tuple(summary) == RUN_SUMMARY_KEYS
        atomic_write_text(folder / RUN_SUMMARY_FILE, json.dumps(summary, indent=2) + "\n")


def _answer(rng, rec: ParticipantRecorder, questionnaire: Questionnaire, vibrotactile: bool) -> None:
    """Answer every item of ``questionnaire`` through the recorder (optional ones sometimes skipped)."""
    for item in questionnaire.items:
        if item.optional and rng.random() < SKIP_OPTIONAL:
            rec.answer(questionnaire.id, item.id, None)
        elif isinstance(item, LikertItem):
            p_agree = GROUP_AGREE.get(item.group, DEFAULT_AGREE)
            if item.group == "feedback" and not vibrotactile:
                p_agree = NO_VIBRATION_AGREE
            u = rng.random()
            if u < p_agree:
                value = int(rng.integers(4, item.scale + 1))
            elif u < p_agree + (1 - p_agree) / 2:
                value = 3
            else:
                value = int(rng.integers(1, 3))
            rec.answer(questionnaire.id, item.id, value)
        elif isinstance(item, ChoiceItem):
            rec.answer(questionnaire.id, item.id, str(rng.choice(item.options)))
        else:
            rec.answer(questionnaire.id, item.id, str(rng.choice(_COMMENTS)))


def _ar_noise(rng, n: int, phi: float) -> np.ndarray:
    """Unit-variance AR(1) noise (smooth, like a force signal), via an IIR filter on white noise."""
    white = rng.normal(0, np.sqrt(1 - phi**2), n)
    out = np.empty(n)
    acc = rng.normal()
    for i in range(n):  # n <= a few hundred: cheap
        acc = phi * acc + white[i]
        out[i] = acc
    return out
