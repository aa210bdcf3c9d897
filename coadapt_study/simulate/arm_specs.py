"""The ablation arms of ``coadapt compare`` and ``coadapt simulate --arms``, as one table of records.

Every arm trains the protocol's PPO (same hyper-parameters, one update per episode) on one task with
the same test schedule (``learning.evaluation``), and stops at its sustained success (the first of
``learning.evaluation.sustain_tests`` + 1 consecutive passing tests, :mod:`coadapt_study.learning.success`)
or at the cap. The arms differ only in who adds force during the human phase (the task block's
``max_episodes``) and what PPO learns from it; afterwards every arm continues autonomously. The
planner, the runner, the reports and ``--help`` are built from :data:`ARM_SPECS` (which imports nothing
heavy: the CLI reads it at start-up).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from coadapt_study.errors import ProtocolError

Pusher = Literal["none", "participant", "teacher"]


@dataclass(frozen=True, slots=True)
class ArmSpec:
    """One arm.

    Attributes:
        name: the arm's name on the command line and in every table.
        pusher: who adds force in the human phase: nobody, the unit's synthetic participant, or the
            scripted teacher (the human's full press, fading linearly to 0 over the phase).
        store_executed: PPO stores the executed (superposed) action on human-moved ticks.
        importance: with ``store_executed``, the log-probability stored with it: ``protocol``
            (``learning.coadaptive.importance``), ``behaviour``, ``recomputed`` or ``decoupled``
            (ppo/algorithm/rules.py).
        demonstrations: ``none``; ``dapg``, DAPG's behaviour cloning and decaying likelihood term for the
            whole run; ``bc``, regression of the policy mean on its own mean shifted by the human's push,
            ``mu_old(s) + h'``, instead of PPO's policy gradient during the human phase (HG-DAgger-style),
            then PPO.
        from_baseline: the arm is PPO alone, so a finished PPO-only baseline of the same task and seed
            stands in for it (``coadapt simulate``).
        summary: one line for ``--help`` and the reports.
    """

    name: str
    pusher: Pusher
    store_executed: bool
    importance: Literal["protocol", "behaviour", "recomputed", "decoupled"]
    demonstrations: Literal["none", "dapg", "bc"]
    from_baseline: bool
    summary: str


#: The arms, in report order; the reference arm of every comparison is ``ppo_only``.
ARM_SPECS: tuple[ArmSpec, ...] = (
    ArmSpec("ppo_only", "none", False, "protocol", "none", True, "PPO alone, no human"),
    ArmSpec(
        "coadaptive", "participant", True, "protocol", "none", False,
        "the paper's method: PPO stores the superposed action, with the protocol's importance weight",
    ),
    ArmSpec(
        "coadaptive_recomputed", "participant", True, "recomputed", "none", False,
        "the superposed action stored with pi_old recomputed at it (every ratio starts at 1)",
    ),
    ArmSpec(
        "coadaptive_decoupled", "participant", True, "decoupled", "none", False,
        "the superposed action stored with the decoupled objective (clip centred at 1, weight "
        "min(rho_bar, r0))",
    ),
    ArmSpec(
        "disturbance", "participant", False, "protocol", "none", False,
        "the participant pushes, PPO stores its own sampled action (the human is environment)",
    ),
    ArmSpec(
        "scripted_teacher", "teacher", True, "protocol", "none", False,
        "a full press fading linearly to 0 N over the human phase, superposed action stored",
    ),
    ArmSpec(
        "dapg", "participant", False, "protocol", "dapg", False,
        "DAPG: behaviour cloning on the human-moved executed actions, then PPO on its own samples plus "
        "DAPG's decaying likelihood of them",
    ),
    ArmSpec(
        "bc_shifted_mean", "participant", False, "protocol", "bc", False,
        "HG-DAgger-style: the policy mean regressed on itself plus the human's shift, mu_old(s) + h', "
        "in the human phase, then PPO",
    ),
)  # fmt: skip

#: The arms by name.
ARMS: dict[str, ArmSpec] = {a.name: a for a in ARM_SPECS}
#: The arm every comparison is made against.
REFERENCE_ARM = "ppo_only"


def arm_names_help() -> str:
    """The arms for ``--help``: ``name: summary`` per arm."""
    return "; ".join(f"{a.name}: {a.summary}" for a in ARM_SPECS)


def parse_arms(text: str) -> tuple[str, ...]:
    """``--arms``: comma-separated arm names, ``all`` or ``none``, in the table's order.

    Raises:
        ProtocolError: an unknown arm, or no name at all (an empty value is more likely a lost shell
            variable than a wish for no arms, which is spelt ``none``); the message lists the valid ones.
    """
    t = text.strip().lower()
    valid = f"valid: {', '.join(ARMS)}, all, none"
    if t == "all":
        return tuple(ARMS)
    if t == "none":
        return ()
    names = [n.strip() for n in t.split(",") if n.strip()]
    if not names:
        raise ProtocolError(f"--arms: {text!r} names no arm; {valid}")
    bad = [n for n in names if n not in ARMS]
    if bad:
        raise ProtocolError(f"--arms: unknown arm(s) {', '.join(bad)}; {valid}")
    return tuple(a for a in ARMS if a in names)
