"""The column contract of an arm run's ``update_diagnostics.csv``: one row per PPO update, how it moved
the policy on the human-moved ticks of its rollout (:class:`UpdateDiagnostics`).

Each field's unit and description are written here once, as field metadata (:func:`.columns.column`);
the data dictionary (:mod:`.dictionary`) and the docs' data reference read them, and
``ppo/diagnostics.py`` computes the values. Actions are normalised to [-1, 1].
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from coadapt_study.recording.columns import column

#: The per-update file of an arm run's folder.
UPDATE_DIAGNOSTICS_FILE = "update_diagnostics.csv"
_NAN = float("nan")


@dataclass(frozen=True, slots=True)
class UpdateDiagnostics:
    """One PPO update seen from the human-moved ticks of its rollout. Field order is the file's column
    order; NaN where a value is undefined (no human-moved tick, or no probe of the update)."""

    update: int = column("", "1-based update count")
    human_ticks: int = column("", "ticks of the rollout where a human force moved the action")
    mean_shift_toward_executed: float = column(
        "1",
        "how far the policy mean moved toward the executed action, as a fraction of the distance from "
        "pi_old's mean (0: not at all, 1: all the way), mean over human-moved ticks",
    )
    executed_tail_sigmas: float = column(
        "1",
        "distance of the executed action from pi_old's mean in exploration sds, mean over human-moved ticks",
    )
    ratio_start_human: float = column(
        "1",
        "mean over human-moved ticks of pi_old(stored action) / exp(stored log-probability): PPO's ratio "
        "at the update's first minibatch step (1 when the log-probability was recomputed at the stored "
        "action)",
    )
    clip_fraction_human: float = column(
        "1",
        "fraction of human-moved ticks whose ratio pi_new / exp(stored log-probability) left "
        "1 +/- clip_range after the update",
    )
    clip_fraction_other: float = column("1", "clip_fraction_human over the other ticks of the rollout")
    sigma_mean: float = column("1", "exploration sd of pi_old, mean over the action dimensions")
    advantage_human_mean: float = column(
        "1", "mean GAE advantage (before normalisation) of the human-moved ticks"
    )
    advantage_other_mean: float = column("1", "mean GAE advantage (before normalisation) of the other ticks")
    advantage_sd: float = column("1", "sd of the GAE advantage over the rollout")
    explained_variance: float = column(
        "1", "of the returns by pi_old's value estimates (SB3's train/explained_variance)"
    )
    human_share: float = column("1", "human-moved ticks / ticks of the rollout", default=_NAN)
    r0_q10: float = column(
        "1",
        "10th percentile over human-moved ticks of r0 = pi_old(a + h|s) / pi_old(a|s) (the unclipped "
        "superposition), whatever the arm stores",
        default=_NAN,
    )
    r0_q50: float = column("1", "median over human-moved ticks of r0 (see r0_q10)", default=_NAN)
    r0_q90: float = column("1", "90th percentile over human-moved ticks of r0 (see r0_q10)", default=_NAN)
    zero_gradient_share_human: float = column(
        "1",
        "share of the human-moved ticks whose surrogate term had no gradient in the first epoch (the min "
        "picked the clipped, constant term)",
        default=_NAN,
    )
    clip_fraction_first_step: float = column(
        "1",
        "PPO's clip fraction of the first minibatch at the first step, before any parameter moved (0 when "
        "every ratio starts at 1)",
        default=_NAN,
    )
    approx_kl_first_step: float = column(
        "1",
        "PPO's approximate KL of the first minibatch at the first step, before any parameter moved",
        default=_NAN,
    )


#: The columns of :data:`UPDATE_DIAGNOSTICS_FILE`: the fields of :class:`UpdateDiagnostics`.
UPDATE_DIAGNOSTICS_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(UpdateDiagnostics))
