"""The ablation arms of ``coadapt compare``, ``coadapt sweep`` and ``coadapt simulate --arms``, as one table.

Every arm trains the protocol's PPO (same hyper-parameters, one update per episode) on one task with
the same test schedule (``learning.evaluation``), and stops at its sustained success (the first of
``learning.evaluation.sustain_tests`` + 1 consecutive passing tests, :mod:`coadapt_study.learning.success`)
or at the cap. The arms differ only in who adds force during the human phase (the task block's
``max_episodes``) and what PPO learns from it; afterwards every arm continues autonomously.

This module is the only place an arm is named. Everything else reads the table: the planner, the arm
run (its pusher and learning rule come from the record's fields), the statistics (their reference is
:data:`REFERENCE_ARM`), the reports, ``--help`` and the examples of ``compare`` and ``sweep``, and the
benchmark of the shipped sweep maps. It imports nothing of the package but its errors (the CLI reads it
at start-up, and ``analysis/`` reads it without the simulator or PPO).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from coadapt_study.errors import ProtocolError

Pusher = Literal["none", "participant", "teacher"]
Importance = Literal["protocol", "behaviour", "recomputed", "decoupled"]
Demonstrations = Literal["none", "dapg", "bc"]


@dataclass(frozen=True, slots=True)
class ArmSpec:
    """One arm.

    Attributes:
        name: the arm's name on the command line and in every table.
        summary: one line for ``--help`` and the reports.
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
            stands in for it (``coadapt simulate``), and the baseline runs of a recorded study are this
            arm's runs in the analysis (``analysis/force_error.py``).
        reference: the arm every comparison is made against (exactly one arm).
        shipped_maps: the arm is one of the arms the two shipped sweep maps ran (``docs/sweeps.md``;
            ``coadapt bench sweep`` projects them, and they are the examples of ``--arms``).

    A field left out has its default: the arm's own sampled action stored, the protocol's importance
    rule, no demonstration term.
    """

    name: str
    summary: str
    pusher: Pusher
    store_executed: bool = False
    importance: Importance = "protocol"
    demonstrations: Demonstrations = "none"
    from_baseline: bool = False
    reference: bool = False
    shipped_maps: bool = False


#: The arms, in report order.
ARM_SPECS: tuple[ArmSpec, ...] = (
    ArmSpec(
        "ppo_only",
        "PPO alone, no human",
        pusher="none",
        from_baseline=True,
        reference=True,
        shipped_maps=True,
    ),
    ArmSpec(
        "coadaptive",
        "the paper's method: PPO stores the superposed action, with the protocol's importance weight",
        pusher="participant",
        store_executed=True,
        shipped_maps=True,
    ),
    ArmSpec(
        "coadaptive_recomputed",
        "the superposed action stored with pi_old recomputed at it (every ratio starts at 1)",
        pusher="participant",
        store_executed=True,
        importance="recomputed",
        shipped_maps=True,
    ),
    ArmSpec(
        "coadaptive_decoupled",
        "the superposed action stored with the decoupled objective (clip centred at 1, weight "
        "min(rho_bar, r0))",
        pusher="participant",
        store_executed=True,
        importance="decoupled",
        shipped_maps=True,
    ),
    ArmSpec(
        "disturbance",
        "the participant pushes, PPO stores its own sampled action (the human is environment)",
        pusher="participant",
        shipped_maps=True,
    ),
    ArmSpec(
        "scripted_teacher",
        "a full press fading linearly to 0 N over the human phase, superposed action stored",
        pusher="teacher",
        store_executed=True,
    ),
    ArmSpec(
        "dapg",
        "DAPG: behaviour cloning on the human-moved executed actions, then PPO on its own samples plus "
        "DAPG's decaying likelihood of them",
        pusher="participant",
        demonstrations="dapg",
    ),
    ArmSpec(
        "bc_shifted_mean",
        "HG-DAgger-style: the policy mean regressed on itself plus the human's shift, mu_old(s) + h', "
        "in the human phase, then PPO",
        pusher="participant",
        demonstrations="bc",
    ),
)

#: The arms by name.
ARMS: dict[str, ArmSpec] = {a.name: a for a in ARM_SPECS}
#: The valid values of ``--arms``, for messages.
_VALID = f"valid: {', '.join(ARMS)}, all, none"
#: The arm every comparison is made against (the record with ``reference``).
REFERENCE_ARM: str = next(a.name for a in ARM_SPECS if a.reference)
#: The arm a PPO-only baseline run is (the record with ``from_baseline``): a recorded study's baseline
#: runs are this arm's runs, and ``coadapt simulate`` reads this arm's runs from them.
BASELINE_ARM: str = next(a.name for a in ARM_SPECS if a.from_baseline)
#: The arms of the shipped sweep maps, in the table's order.
SHIPPED_MAP_ARMS: tuple[str, ...] = tuple(a.name for a in ARM_SPECS if a.shipped_maps)


def arm_names_help() -> str:
    """The arms for ``--help``: ``name: summary`` per arm."""
    return "; ".join(f"{a.name}: {a.summary}" for a in ARM_SPECS)


def arms_example() -> str:
    """An ``--arms`` value for the commands' examples: the arms of the shipped sweep maps."""
    return ",".join(SHIPPED_MAP_ARMS)


def parse_arms(text: str) -> tuple[str, ...]:
    """``--arms``: comma-separated arm names, ``all`` or ``none``, in the table's order.

    Raises:
        ProtocolError: an unknown arm, or no name at all (an empty value is more likely a lost shell
            variable than a wish for no arms, which is spelt ``none``); the message lists the valid ones.
    """
    t = text.strip().lower()
    if t == "all":
        return tuple(ARMS)
    if t == "none":
        return ()
    names = [n.strip() for n in t.split(",") if n.strip()]
    if not names:
        raise ProtocolError(f"--arms: {text!r} names no arm; {_VALID}")
    return check_arms(names)


def check_arms(names: Sequence[str]) -> tuple[str, ...]:
    """``names`` in the table's order, each once.

    Raises:
        ProtocolError: a name that is not an arm; the message lists the valid ones.
    """
    bad = [n for n in names if n not in ARMS]
    if bad:
        raise ProtocolError(f"--arms: unknown arm(s) {', '.join(bad)}; {_VALID}")
    return tuple(a for a in ARMS if a in names)
