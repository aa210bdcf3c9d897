"""Planning arm runs: every arm on every task for every unit, paired
(:mod:`coadapt_study.simulate.units`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from coadapt_study.arms import ARMS
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.records import arm_run_dirname
from coadapt_study.simulate.comparison.run import ArmJob


@dataclass(frozen=True, slots=True)
class Unit:
    """One paired unit: its participant (cohort index and condition) and PPO seed."""

    id: str
    index: int
    seed: int
    condition: str
    vibrotactile: bool


def plan_arm_jobs(
    protocol: ProtocolSource,
    tasks: Sequence[int],
    arms: Sequence[str],
    units: Sequence[Unit],
    cohort_seed: int,
    caps: dict[int, int],
    tensorboard: Path | None = None,
    folder: Path | None = None,
    group: str = "",
) -> list[ArmJob]:
    """The arm runs, task by task, arm by arm (the table's order), unit by unit.

    ``caps``: the cap on episodes per task. ``folder``: where the runs' folders go
    (``<folder>/T1-coadaptive-P03``), or None (nothing written). An arm without a participant runs the
    unit's seed with condition ``none``.
    """
    jobs = []
    for task in tasks:
        for arm in (a for a in ARMS if a in arms):
            participant = ARMS[arm].pusher == "participant"
            for u in units:
                jobs.append(
                    ArmJob(
                        arm=arm,
                        task=task,
                        unit=u.id,
                        seed=u.seed,
                        episodes=caps[task],
                        protocol=protocol,
                        cohort_seed=cohort_seed,
                        index=u.index,
                        vibrotactile=u.vibrotactile,
                        condition=u.condition if participant else "none",
                        tensorboard=tensorboard,
                        group=group,
                        out=None if folder is None else folder / arm_run_dirname(task, arm, u.id),
                    )
                )
    return jobs
