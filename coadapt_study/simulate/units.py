"""The sampling units of a simulated study and of its comparisons: participant ids and PPO seeds.

Unit ``i`` (0-based) of the cohort sampled with ``cohort_seed`` is participant ``P{i+1:02d}``, whose
session trains PPO from seed ``cohort_seed * SIMULATION_SEED_STRIDE + i`` (the stride is 1000). Every
arm of a comparison runs unit ``i`` with that same seed (and, where a participant pushes, that same
participant), so the arms are paired unit by unit, and with cohort seed 0 the PPO-only baseline of seed
``i`` is unit ``i``'s run of the arm that is PPO alone (:data:`coadapt_study.arms.BASELINE_ARM`).
"""

from __future__ import annotations

from coadapt_study.seeds import SIMULATION_SEED_STRIDE


def participant_id(index: int) -> str:
    """P01, P02, ... P999 (the protocol's default id pattern)."""
    return f"P{index + 1:02d}"


def participant_index(pid: str) -> int:
    """The 0-based cohort index of ``P01``, ``P02``, ..."""
    return int(pid[1:]) - 1


def unit_seed(cohort_seed: int, index: int) -> int:
    """PPO's seed for unit ``index`` of the cohort sampled with ``cohort_seed``."""
    return cohort_seed * SIMULATION_SEED_STRIDE + index
