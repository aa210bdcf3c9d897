"""Ablation arms of ``coadapt simulate``: does the superposed action help, or the human in the loop?

Every arm trains the protocol's PPO (same hyper-parameters, one update per episode) on one task and
runs the same test schedule (``learning.evaluation``): an autonomous, deterministic test episode (not
trained on, not shown to anyone) after every episode for the first 100 episodes, then after every
5th. ``episodes_to_success`` is the episode after which the first test succeeded (None: none within
the cap). The arms differ only in who adds force during the human phase (the task block's
``max_episodes``) and what PPO stores:

========================  =====================================  ==============================
arm                       force added in the human phase         PPO stores on human ticks
========================  =====================================  ==============================
``ppo_only``              none                                   the sampled action
``coadaptive``            the synthetic participant              the executed (superposed) one
``disturbance``           the synthetic participant              the sampled action
``scripted_teacher``      100 N fading linearly to 0             the executed (superposed) one
``dapg``                  the synthetic participant              sampled + DAPG's decaying BC term
========================  =====================================  ==============================

After the human phase every arm continues autonomously up to the cap, so all arms are compared on
the same total episode count. The scripted teacher's 100 N is the human's full range: in the paper's
regime the missing force at the untrained mean is ~107 N (68 N − (150 − 1.95·100 + 6.4) N,
docs/regime.md), more than a person can add. DAPG's weights are the paper's (Rajeswaran et al., 2018:
lambda0 = 0.1, lambda1 = 0.95), fixed before any comparison.

Each arm run is a picklable :class:`ArmJob`, run like every other simulation job by
:func:`coadapt_study.simulate.jobs.run_job` (local worker processes or Ray tasks); its result's
``detail`` is an :class:`ArmOutcome` as a dict, with the per-update diagnostics of the human arms.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: The arms, in report order.
ARMS: tuple[str, ...] = ("ppo_only", "coadaptive", "disturbance", "scripted_teacher", "dapg")
#: Arms with a synthetic participant in the loop.
PARTICIPANT_ARMS = frozenset({"coadaptive", "disturbance", "dapg"})
#: DAPG's (lambda0, lambda1), from Rajeswaran et al. (2018), section IV: fixed, never tuned here.
DAPG_WEIGHTS = (0.1, 0.95)
#: The columns of ``comparison.csv``.
COMPARISON_COLUMNS = ("arm", "task", "unit", "episodes_to_success", "success")


def parse_arms(text: str) -> tuple[str, ...]:
    """``--arms``: comma-separated arm names, ``all`` or ``none``.

    Raises:
        ProtocolError: an unknown arm (the message lists the valid ones).
    """
    from coadapt_study.errors import ProtocolError

    t = text.strip().lower()
    if t == "all":
        return ARMS
    if t in ("", "none"):
        return ()
    names = tuple(dict.fromkeys(n.strip() for n in t.split(",") if n.strip()))
    bad = [n for n in names if n not in ARMS]
    if bad:
        raise ProtocolError(f"--arms: unknown arm(s) {', '.join(bad)}; valid: {', '.join(ARMS)}, all, none")
    return names


def teacher_press_n(episode: int, human_episodes: int, force_max_n: float) -> float:
    """The scripted teacher's press in (1-based) ``episode``: full, fading linearly, 0 after the phase."""
    if episode > human_episodes or human_episodes <= 0:
        return 0.0
    return force_max_n * (1.0 - (episode - 1) / human_episodes)


@dataclass(frozen=True, slots=True)
class ArmJob:
    """One arm on one task for one unit (a baseline seed, or a participant of the cohort).

    Attributes:
        arm: one of :data:`ARMS`.
        task: 1, 2 or 3.
        unit: the seed (``s0``) or the participant id (``P01``) in the comparison.
        seed: PPO's seed.
        episodes: the cap on training episodes (human phase included).
        protocol: the protocol file.
        cohort_seed / index: the participant is ``sample_cohort(..., cohort_seed)[index]``.
        vibrotactile: the participant's condition has rumble.
        tensorboard: ``--tensorboard`` folder, or None.
        out: the run folder (``<simulation>/arms/T1-coadaptive-P03``): :func:`run_arm` appends a curve
            row as each episode ends and writes the outcome last (``recording.records``, ARM_*); None:
            nothing is written (the outcome is only returned).
    """

    arm: str
    task: int
    unit: str
    seed: int
    episodes: int
    protocol: Path
    cohort_seed: int = 0
    index: int = 0
    vibrotactile: bool = True
    tensorboard: Path | None = None  # ``--tensorboard`` folder: PPO's statistics to ``<it>/arm-...``
    out: Path | None = None

    @property
    def name(self) -> str:
        """Label for progress and reports."""
        return f"arm {self.arm} T{self.task} {self.unit}"


@dataclass(frozen=True, slots=True)
class ArmOutcome:
    """What one arm run gave (episodes are 1-based; None: no success within the cap)."""

    arm: str
    task: int
    unit: str
    condition: str
    episodes_to_success: int | None
    episodes_run: int
    human_episodes: int
    success_in_human_phase: bool
    tests: list[tuple[int, float]] = field(default_factory=list)  # (episode, test MAE ratio)
    diagnostics: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0
    #: ``run``: this arm was trained; ``baseline``: read from the PPO-only baseline run of the same
    #: task and seed (``ppo_only`` only, :mod:`coadapt_study.simulate.from_baseline`).
    source: str = "run"

    @property
    def success(self) -> bool:
        """Some test succeeded within the cap."""
        return self.episodes_to_success is not None

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ArmOutcome:
        """Back from :func:`dataclasses.asdict` (a job result's ``detail``)."""
        data = dict(data)
        data["tests"] = [tuple(t) for t in data.get("tests", [])]
        return cls(**data)


class TeacherForce:
    """The scripted teacher as a human force source: a constant press per episode (N)."""

    def __init__(self) -> None:
        self.press_n = 0.0

    def reset(self) -> None:
        """Nothing to forget."""

    def after_step(self, info: Any) -> float:
        """The episode's press."""
        return self.press_n


def participant_channel(job: ArmJob, protocol: Any) -> Any:
    """The cohort participant on its channel, after the training demonstration of its condition."""
    from coadapt_study.human.channel import HumanChannel
    from coadapt_study.human.cohort_device import cohort_spec, make_cohort_device
    from coadapt_study.human.feedback import vibrotactile_intensity

    tick_s = protocol.learning.tick_s
    spec = cohort_spec(job.cohort_seed, job.index)
    device = make_cohort_device(spec.removeprefix("synthetic:"), protocol.human.device, tick_s).open()
    if job.vibrotactile and protocol.study is not None:  # the session's feedback demonstration
        for err in protocol.study.training.rumble_sweep_errors_n:
            device.send_feedback(vibrotactile_intensity(err, protocol.human.feedback))
        device.send_feedback(0.0)
    device.begin_task(job.task)
    return HumanChannel(device, protocol.human.feedback, job.vibrotactile, tick_s)


def human_phase_episodes(protocol: Any, task: int) -> int:
    """The human phase of ``task``: its block's ``max_episodes`` (0 without a study section)."""
    if protocol.study is None:
        return 0
    for block in protocol.study.blocks:
        if block.task == task:
            return block.max_episodes
    return 0


def run_arm(job: ArmJob, on_episode: Callable[[int], None] | None = None) -> ArmOutcome:
    """Train one arm (see the module docstring) and return its outcome."""
    from coadapt_study.ppo.evaluation import is_test_episode
    from coadapt_study.ppo.tensorboard import training_logger
    from coadapt_study.ppo.training import EpisodeTrainer
    from coadapt_study.protocol.loader import load_protocol

    if job.arm not in ARMS:
        raise ValueError(f"unknown arm {job.arm!r}; valid: {', '.join(ARMS)}")
    t0 = time.perf_counter()
    protocol = load_protocol(job.protocol)
    run = f"arm-{job.arm}-T{job.task}-{job.unit}"
    log = None if job.tensorboard is None else training_logger(job.tensorboard, run)
    trainer = EpisodeTrainer(protocol, job.task, job.seed, log=log)
    model = trainer.model
    model.store_executed = job.arm in ("coadaptive", "scripted_teacher")
    model.demo_weight = DAPG_WEIGHTS if job.arm == "dapg" else None
    model.record_diagnostics = job.arm != "ppo_only"
    human_eps = 0 if job.arm == "ppo_only" else min(human_phase_episodes(protocol, job.task), job.episodes)
    teacher = TeacherForce()
    source: Any = None
    if job.arm in PARTICIPANT_ARMS:
        source = participant_channel(job, protocol)
    elif job.arm == "scripted_teacher":
        source = teacher
    condition = ("vibrotactile" if job.vibrotactile else "visual") if job.arm in PARTICIPANT_ARMS else "none"
    curve = None if job.out is None else _ArmCurve(job.out)
    tests: list[tuple[int, float]] = []
    first: int | None = None
    episode = 0
    for episode in range(1, job.episodes + 1):
        in_phase = episode <= human_eps
        trainer.set_human(source if in_phase else None)
        teacher.press_n = teacher_press_n(episode, human_eps, protocol.human.device.force_max_n)
        trained = trainer.train_episode()
        result = None
        if is_test_episode(episode, protocol.learning.evaluation):
            result = trainer.test()
            tests.append((episode, float(result.ratio)))
        if curve is not None:
            curve.append(episode, trained.summary, result)
        if on_episode is not None:
            on_episode(episode)
        if result is not None and result.success:
            first = episode
            break
    diagnostics = [dataclasses.asdict(d) for d in model.update_log]
    outcome = ArmOutcome(
        arm=job.arm, task=job.task, unit=job.unit, condition=condition, episodes_to_success=first,
        episodes_run=episode, human_episodes=human_eps,
        success_in_human_phase=first is not None and first <= human_eps, tests=tests,
        diagnostics=diagnostics, seconds=time.perf_counter() - t0,
    )  # fmt: skip
    if curve is not None:
        curve.finish(outcome)
    return outcome


class _ArmCurve:
    """An arm run's folder: a curve row appended (and fsynced) per episode, the outcome written last."""

    def __init__(self, out: Path) -> None:
        from coadapt_study.ppo.baseline import prepare_run_folder
        from coadapt_study.recording.recorder import csv_line
        from coadapt_study.recording.records import ARM_CURVE_COLUMNS

        prepare_run_folder(out)  # refuses a folder that is not empty: a run is never overwritten
        self.out = out
        self.header = csv_line(ARM_CURVE_COLUMNS)

    def append(self, episode: int, s: Any, test: Any) -> None:
        """One episode's row (``s``: its EpisodeSummary; ``test``: its TestResult, or None): a baseline
        run's row (:func:`~coadapt_study.ppo.baseline.curve_row`) plus the human's mean press."""
        from coadapt_study.ppo.baseline import curve_row
        from coadapt_study.recording.atomic import append_line
        from coadapt_study.recording.recorder import csv_line
        from coadapt_study.recording.records import ARM_CURVE_COLUMNS, ARM_CURVE_FILE

        row = curve_row(episode, s, test) | {"f_human_mean_n": s.f_human_mean_n}
        line = csv_line([row[c] for c in ARM_CURVE_COLUMNS])
        append_line(self.out / ARM_CURVE_FILE, line, header=self.header)

    def finish(self, outcome: ArmOutcome) -> None:
        """Write the outcome (atomically; its presence marks the run finished)."""
        import json

        from coadapt_study.recording.atomic import atomic_write_text
        from coadapt_study.recording.records import ARM_OUTCOME_FILE

        text = json.dumps(dataclasses.asdict(outcome), indent=2) + "\n"
        atomic_write_text(self.out / ARM_OUTCOME_FILE, text)


def load_arm_outcome(out: Path) -> ArmOutcome | None:
    """The outcome of the finished arm run in folder ``out``, or None (no outcome file: unfinished)."""
    import json

    from coadapt_study.recording.records import ARM_OUTCOME_FILE

    path = out / ARM_OUTCOME_FILE
    if not path.is_file():
        return None
    return ArmOutcome.from_dict(json.loads(path.read_text(encoding="utf-8")))


def plan_arm_jobs(
    protocol: Any,
    protocol_path: Path,
    tasks: Sequence[int],
    arms: Sequence[str],
    seeds: Sequence[int],
    participants: Sequence[tuple[str, int, bool]],
    cohort_seed: int,
    episodes: dict[int, int],
    tensorboard: Path | None = None,
    folder: Path | None = None,
) -> list[ArmJob]:
    """The jobs: baseline-like arms per seed, participant arms per participant (id, index, vibrotactile).

    ``episodes``: the cap per task. The scripted teacher runs per seed (it has no persona). ``folder``:
    where the runs' folders go (``<folder>/T1-coadaptive-P03``, :attr:`ArmJob.out`), or None.
    """
    from coadapt_study.recording.records import arm_run_dirname

    unknown = [a for a in arms if a not in ARMS]
    if unknown:
        raise ValueError(f"unknown arm(s) {', '.join(unknown)}; valid: {', '.join(ARMS)}")

    def out(task: int, arm: str, unit: str) -> Path | None:
        return None if folder is None else folder / arm_run_dirname(task, arm, unit)

    jobs: list[ArmJob] = []
    for task in tasks:
        for arm in arms:
            if arm in PARTICIPANT_ARMS:
                for pid, index, vib in participants:
                    seed = cohort_seed * 1000 + index
                    job = ArmJob(arm, task, pid, seed, episodes[task], protocol_path, cohort_seed, index, vib)
                    jobs.append(dataclasses.replace(job, tensorboard=tensorboard, out=out(task, arm, pid)))
            else:
                for s in seeds:
                    unit = f"s{s}"
                    job = ArmJob(arm, task, unit, s, episodes[task], protocol_path)
                    jobs.append(dataclasses.replace(job, tensorboard=tensorboard, out=out(task, arm, unit)))
    return jobs


def write_comparison(outcomes: Iterable[ArmOutcome], out: Path) -> Path:
    """``comparison.csv`` (arm, task, unit, episodes_to_success, success), ``arms_detail.csv`` and
    ``arm_diagnostics.csv`` (one row per update of each human arm) into ``out``."""
    import pandas as pd

    rows = list(outcomes)
    out.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame(
        [{"arm": o.arm, "task": o.task, "unit": o.unit, "episodes_to_success": o.episodes_to_success,
          "success": o.success} for o in rows],
        columns=list(COMPARISON_COLUMNS),
    )  # fmt: skip
    table["episodes_to_success"] = table["episodes_to_success"].astype("Int64")
    path = out / "comparison.csv"
    table.to_csv(path, index=False)
    detail = pd.DataFrame(
        [{"arm": o.arm, "task": o.task, "unit": o.unit, "condition": o.condition,
          "episodes_to_success": o.episodes_to_success, "success": o.success,
          "success_in_human_phase": o.success_in_human_phase, "human_episodes": o.human_episodes,
          "episodes_run": o.episodes_run, "best_test_ratio": min((r for _, r in o.tests), default=None),
          "seconds": round(o.seconds, 1), "source": o.source} for o in rows]
    )  # fmt: skip
    detail.to_csv(out / "arms_detail.csv", index=False)
    diag = [{"arm": o.arm, "task": o.task, "unit": o.unit, **d} for o in rows for d in o.diagnostics]
    pd.DataFrame(diag).to_csv(out / "arm_diagnostics.csv", index=False)
    return path


@dataclass(frozen=True, slots=True)
class ArmSummary:
    """Median and interquartile range of ``episodes_to_success`` over an arm's units (failures = cap)."""

    arm: str
    task: int
    units: int
    successes: int
    median: float | None
    q1: float | None
    q3: float | None


def summarise(outcomes: Iterable[ArmOutcome], caps: dict[tuple[str, int], int]) -> list[ArmSummary]:
    """Per (arm, task): median and IQR, a unit without success counted at its cap (censored: a lower
    bound, so the median is a lower bound too when half or more failed; then it is reported as None)."""
    groups: dict[tuple[str, int], list[ArmOutcome]] = {}
    for o in outcomes:
        groups.setdefault((o.arm, o.task), []).append(o)
    out = []
    for arm in ARMS:
        for (a, task), items in sorted(groups.items(), key=lambda kv: kv[0][1]):
            if a != arm:
                continue
            values = [o.episodes_to_success or caps[(a, task)] + 1 for o in items]
            ok = sum(o.success for o in items)
            q1, med, q3 = (float(v) for v in np.percentile(values, [25, 50, 75]))
            median_known = ok * 2 > len(items)
            out.append(
                ArmSummary(
                    a,
                    task,
                    len(items),
                    ok,
                    med if median_known else None,
                    q1,
                    q3 if ok == len(items) else None,
                )
            )
    return out


def arms_markdown(outcomes: Sequence[ArmOutcome], caps: dict[tuple[str, int], int]) -> str:
    """The arms section of ``reproduction.md``: each arm beside the paper, ratios to ``ppo_only``,
    by condition, and the diagnostics of the co-adaptive arm."""
    paper = {1: ("≈ 10", "≈ 600"), 2: ("15", "≈ 700"), 3: ("6 + ≈ 100", "≈ 400")}
    lines = [
        "## Ablation arms",
        "",
        "Same PPO, same test schedule (a test after every episode for the first 100, then every 5;",
        "tests are not trained on). `episodes_to_success`: the episode after which the first test",
        "succeeded. A unit without success counts as cap + 1 in the quartiles (censored); a median is",
        "given only when more than half of the units succeeded, Q3 only when all did.",
        "",
        "| task | arm | units | succeeded | median | IQR | ratio of medians to ppo_only "
        "| paper (human vs PPO) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    summary = summarise(outcomes, caps)
    ppo = {s.task: s.median for s in summary if s.arm == "ppo_only"}

    def fmt(v: float | None) -> str:
        return "–" if v is None else f"{v:g}"

    for s in summary:
        base = ppo.get(s.task)
        ratio = "–" if s.median is None or base is None or s.arm == "ppo_only" else f"{s.median / base:.2f}"
        cap = caps[(s.arm, s.task)]
        iqr = f"{fmt(s.q1)}–{fmt(s.q3) if s.q3 is not None else f'>{cap}'}"
        p = paper.get(s.task, ("", ""))
        lines.append(
            f"| {s.task} | {s.arm} | {s.units} | {s.successes} | {fmt(s.median)} | {iqr} | {ratio} | "
            f"{p[0]} vs {p[1]} |"
        )
    lines += source_note(outcomes)
    lines += [
        "",
        "By condition (participant arms): successes / units, and each unit's episodes_to_success.",
        "",
    ]
    lines += ["| task | arm | vibrotactile | visual only |", "|---|---|---|---|"]
    for task in sorted({o.task for o in outcomes}):
        for arm in ARMS:
            if arm not in PARTICIPANT_ARMS:
                continue
            cells = []
            for cond in ("vibrotactile", "visual"):
                items = [o for o in outcomes if o.arm == arm and o.task == task and o.condition == cond]
                if not items:
                    cells.append("–")
                    continue
                eps = ", ".join(
                    "–" if o.episodes_to_success is None else str(o.episodes_to_success) for o in items
                )
                cells.append(f"{sum(o.success for o in items)}/{len(items)} ({eps})")
            if any(c != "–" for c in cells):
                lines.append(f"| {task} | {arm} | {cells[0]} | {cells[1]} |")
    lines += ["", diagnostics_markdown(outcomes), mechanism_markdown(outcomes)]
    return "\n".join(lines) + "\n"


def source_note(outcomes: Sequence[ArmOutcome]) -> list[str]:
    """Lines naming the units read from the baseline runs instead of trained (none: no lines)."""
    read: dict[tuple[str, int], list[str]] = {}
    for o in outcomes:
        if o.source == "baseline":
            read.setdefault((o.arm, o.task), []).append(o.unit)
    if not read:
        return []
    units = "; ".join(f"{arm} T{task}: {', '.join(u)}" for (arm, task), u in read.items())
    return [
        "",
        f"Read from the PPO-only baseline runs of the same task and seed, not trained again ({units}): the",
        "arm is the baseline run up to its first successful test (same trainer, seed and test schedule).",
    ]


def _mean_diag(outcomes: Sequence[ArmOutcome], arm: str, key: str) -> float | None:
    vals = [
        float(d[key])
        for o in outcomes
        if o.arm == arm
        for d in o.diagnostics[: o.human_episodes]
        if d[key] is not None and not math.isnan(float(d[key]))
    ]
    return float(np.mean(vals)) if vals else None


_MECHANISM = """### Why storing the executed action does not teach here

Measurements first, then the explanation they support (bullets 3-5: consistent with them, not proven).

- The executed actions lie {tail} exploration sds from pi_old's mean (the human's press shifts every
  stored action the same way). When the mean moves by delta, the ratio of such a tail action moves by
  about (a - mu) delta / sigma^2, so the clip (1 +/- epsilon) is reached after a step of only
  ln(1 + epsilon) sigma^2 / |a - mu|: a fraction ln(1 + epsilon) / ((a - mu) / sigma)^2 of the way
  (about 6 % at 1.7 sd, epsilon = 0.2).
- Measured per update on the human-moved ticks: clip fraction {clip_c} (co-adaptive) vs {clip_d}
  (disturbance: the same participant, sampled actions stored). The policy mean moved {shift_c} of the
  way toward the executed actions (scripted teacher, executed stored: {shift_t}; DAPG: {shift_g}).
- With advantages normalised per minibatch (zero mean), an offset shared by every stored action
  carries no advantage signal: sum_i A_i (eps_i + h) = sum_i A_i eps_i; a varying press h acts only
  through its covariance with A (measured: positive at first, negative once the contact is being
  lost, docs/ablations.md). It does move every sample into the tail, where the clip binds.
- The observation's previous-action entry carries the superposed command, so what the policy learns
  is conditioned on the human's press being there; in the autonomous test it is not
  (docs/ablations.md: the policy's own test press falls while the human presses).
- DAPG's term raises log pi(a_executed | s) directly (a likelihood, no ratio, no clip), so it does move
  the mean toward the executed actions; the disturbance arm lets PPO learn from its own samples, the
  human only bringing the tool into contact (the force gradient PPO alone lacks at first).
"""


def mechanism_markdown(outcomes: Sequence[ArmOutcome]) -> str:
    """What the diagnostics say about storing the executed action (the co-adaptive arm), with numbers."""
    if _mean_diag(outcomes, "coadaptive", "clip_fraction_human") is None:
        return ""

    def f(arm: str, key: str, pct: bool = False) -> str:
        v = _mean_diag(outcomes, arm, key)
        return "n/a" if v is None else (f"{100 * v:.0f} %" if pct else f"{v:.2f}")

    return _MECHANISM.format(
        tail=f("coadaptive", "executed_tail_sigmas"),
        clip_c=f("coadaptive", "clip_fraction_human", True),
        clip_d=f("disturbance", "clip_fraction_human", True),
        shift_c=f("coadaptive", "mean_shift_toward_executed"),
        shift_t=f("scripted_teacher", "mean_shift_toward_executed"),
        shift_g=f("dapg", "mean_shift_toward_executed"),
    )


def diagnostics_markdown(outcomes: Sequence[ArmOutcome]) -> str:
    """Mean per-update diagnostics of the human-phase updates, per arm and task."""
    keys = (
        "human_ticks", "mean_shift_toward_executed", "executed_tail_sigmas", "clip_fraction_human",
        "clip_fraction_other", "sigma_mean", "advantage_human_mean", "advantage_other_mean", "advantage_sd",
    )  # fmt: skip
    lines = [
        "### Per-update diagnostics of the human phase (means over units and human-phase updates)",
        "",
        "| task | arm | " + " | ".join(keys) + " |",
        "|---|---|" + "---|" * len(keys),
    ]
    for task in sorted({o.task for o in outcomes}):
        for arm in ARMS:
            rows = [
                d
                for o in outcomes
                if o.arm == arm and o.task == task
                for d in o.diagnostics[: o.human_episodes]
            ]
            if not rows:
                continue
            cells = []
            for k in keys:
                vals = [float(r[k]) for r in rows if r[k] is not None and not math.isnan(float(r[k]))]
                cells.append(f"{np.mean(vals):.3g}" if vals else "–")
            lines.append(f"| {task} | {arm} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
