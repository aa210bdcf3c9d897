"""What co-adaptive PPO learns from a human-moved tick: the learning rule, its importance weights and the
clipped surrogate each rule optimises; the SB3 version and configurations the owned copy implements.

On a human-moved tick the robot executed ``a~ = a + h``: the policy drew ``a ~ pi_old(.|s)`` and the
human's shift ``h`` was already fixed (it enters one agent tick late). The stored action is ``a~``
*before* it is clipped to the action bounds, as SB3 stores its own samples before the env clips them
(:mod:`.rollout`): given ``h`` the behaviour distribution of the unclipped ``a~`` is ``pi_old(. - h|s)``,
a Gaussian whose density at ``a~`` is ``pi_old(a|s)``, so every density ratio below is of two densities,
also where the executed press was at its bound (there the executed action is a point mass, the unclipped
one is not). The env clips the sample before it adds the press, so the robot executed
``clip(clip(a) + h)``: equal to ``clip(a + h)`` unless the sample itself lay beyond a bound, where the
stored ``a + h`` keeps the sample's own excess, as SB3's stored ``a`` does. The three importance rules
(:attr:`LearningRule.importance`, the protocol's ``learning.coadaptive.importance``), with
``r0 = pi_old(a~|s) / pi_old(a|s)``:

- ``behaviour``: the stored log-probability is ``log pi_old(a|s)``, so PPO's ratio is the importance
  ratio ``pi_theta(a~|s) / pi_old(a|s)`` of the shifted behaviour. It starts at ``r0``, not 1: the clip
  centred at 1 then lets the density at ``a~`` grow by ``(1 + eps) / r0`` on a tick with a positive
  advantage, and gives a tick with a negative advantage and ``r0 < 1 - eps`` no gradient at all.
- ``recomputed``: ``log pi_old(a~|s)``: every ratio starts at 1 and there is no importance weight (the
  ablation arm that fixes ``recomputed``, :mod:`coadapt_study.arms`).
- ``decoupled``: the decoupled objective of Hilton, Cobbe & Schulman (2022, "Batch size-invariance for
  policy optimization"; GePPO, Queeney et al., 2021, has the same form): the stored
  log-probability is ``log pi_old(a~|s)`` (the proximal policy, so the clip acts on
  ``rho = pi_theta(a~|s) / pi_old(a~|s)``, centred at 1), and the behaviour's weight
  ``w = min(rho_bar, r0)``, computed once per rollout and detached, multiplies each tick's term:
  ``w * min(rho * A, clip(rho, 1 - eps, 1 + eps) * A)``. ``rho_bar`` truncates the weight as IMPALA's
  V-trace does (Espeholt et al., 2018; ``rho_bar = 1``). Ticks without a human have ``w = 1``.

Under every rule the advantage estimate is SB3's GAE of the stored rewards and values, unchanged: the
value ``V(s)`` does not depend on the action, and no rule reweights the returns (V-trace's corrected
returns are not used). With no human every rule is stock SB3 PPO bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import stable_baselines3
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.vec_env import VecEnv

from coadapt_study.errors import LearningError
from coadapt_study.ppo.policy import unsupported_policy

#: The stable-baselines3 release whose ``collect_rollouts`` and ``PPO.train`` this package copies.
TESTED_SB3_VERSION = "2.9.2"

Importance = Literal["behaviour", "recomputed", "decoupled"]
#: The importance rules, in the protocol's order.
IMPORTANCE_RULES: tuple[str, ...] = ("behaviour", "recomputed", "decoupled")
DemoTerm = Literal["none", "dapg", "bc"]


def require_tested_sb3(version: str | None = None) -> None:
    """Refuse an SB3 other than :data:`TESTED_SB3_VERSION` (this package copies its internals)."""
    found = stable_baselines3.__version__ if version is None else version
    if found != TESTED_SB3_VERSION:
        raise LearningError(
            f"stable-baselines3 {found} is installed, but coadapt-study's PPO copies the internals of "
            f"{TESTED_SB3_VERSION} only: pip install stable-baselines3=={TESTED_SB3_VERSION}"
        )


@dataclass(frozen=True, slots=True)
class LearningRule:
    """What PPO learns from where a human pushed (module docstring, and :mod:`coadapt_study.ppo.algorithm`).

    Attributes:
        store_executed: store the superposed action on human-moved ticks (the paper's method); False: the
            sampled one (the human is part of the environment only).
        importance: ``behaviour``, ``recomputed`` or ``decoupled`` (module docstring).
        rho_bar: ``decoupled``: the truncation of the behaviour weight (dimensionless, > 0).
        demonstrations: ``none``, ``dapg`` (DAPG's decaying likelihood term) or ``bc`` (mean regression).
        policy_gradient: PPO's clipped surrogate is in the loss (False: the ``bc`` human phase).
        dapg_lambda0, dapg_lambda1: DAPG's weight ``lambda0 * lambda1**k`` (normalised-advantage units).
        bc_epochs, bc_batch_size, bc_learning_rate: ``dapg``: behaviour cloning of the policy mean on the
            demonstrations so far, ``bc_epochs`` passes of minibatches of ``bc_batch_size`` with Adam at
            ``bc_learning_rate``, after each update whose rollout added demonstrations (0 epochs: none;
            :mod:`.update`).
    """

    store_executed: bool = True
    importance: Importance = "behaviour"
    rho_bar: float = 1.0
    demonstrations: DemoTerm = "none"
    policy_gradient: bool = True
    dapg_lambda0: float = 0.01
    dapg_lambda1: float = 0.95
    bc_epochs: int = 0
    bc_batch_size: int = 32
    bc_learning_rate: float = 1e-3


@dataclass(slots=True)
class HumanTicks:
    """The human-moved ticks of the last rollout (env 0).

    Attributes:
        mask: per step, a human moved the executed action.
        executed: per step, the executed (clipped) action.
        log_r0: per stored step, ``log pi_old(a~|s) - log pi_old(a|s)`` (0 where no human moved it).
    """

    mask: list[bool] = field(default_factory=list)
    executed: list[np.ndarray] = field(default_factory=list)
    log_r0: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.float32))

    @property
    def count(self) -> int:
        """How many ticks a human moved."""
        return int(sum(self.mask))


def behaviour_weights(rule: LearningRule, log_r0: th.Tensor, moved: np.ndarray) -> th.Tensor | None:
    """The decoupled rule's detached weights ``min(rho_bar, r0)`` per stored step (1 where no human moved
    the action), or None: another rule, or no human-moved tick (the loss is then stock PPO's)."""
    if rule.importance != "decoupled" or not moved.any():
        return None
    w = th.clamp(th.exp(log_r0), max=rule.rho_bar)
    return th.where(th.from_numpy(moved), w, th.ones_like(w))


def clipped_surrogate(
    log_prob: th.Tensor,
    old_log_prob: th.Tensor,
    advantages: th.Tensor,
    clip_range: float,
    weight: th.Tensor | None,
) -> tuple[th.Tensor, th.Tensor]:
    """PPO's clipped policy loss as SB3 writes it, each tick's term times ``weight`` when given (the
    decoupled rule); returns the loss and the ratio the clip acts on."""
    ratio = th.exp(log_prob - old_log_prob)
    policy_loss_1 = advantages * ratio
    policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
    surrogate = th.min(policy_loss_1, policy_loss_2)
    if weight is not None:
        surrogate = weight * surrogate
    return -surrogate.mean(), ratio


def check_supported(model: PPO, env: VecEnv | None = None) -> None:
    """Refuse what the owned rollout and update do not implement, in one line naming it.

    Implemented: one environment on the CPU, SB3's ``RolloutBuffer``, a 1-D float32 ``Box`` observation,
    SB3's Gaussian MLP actor-critic of ``Linear``/``Tanh`` layers (:func:`.policy.unsupported_policy`), no
    state-dependent exploration, no value clipping, no KL target.
    """
    problems = []
    if env is not None and env.num_envs != 1:
        problems.append(f"{env.num_envs} environments (one is implemented)")
    if model.device.type != "cpu":
        problems.append(f"device {model.device}")
    if type(model.rollout_buffer) is not RolloutBuffer:
        problems.append(f"rollout buffer {type(model.rollout_buffer).__name__}")
    if model.use_sde:
        problems.append("state-dependent exploration")
    if model.clip_range_vf is not None:
        problems.append("value clipping")
    if model.target_kl is not None:
        problems.append("a KL target")
    problems += unsupported_policy(model.policy)
    if problems:
        raise LearningError(f"coadapt-study's PPO does not implement: {'; '.join(problems)}")
