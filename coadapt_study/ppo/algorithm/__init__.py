"""Co-adaptive PPO: stable-baselines3's PPO whose rollout and update are owned here, for SB3 2.9.2 only.

The method (paper, section II.C). The robot executes the superposition ``a~ = a + h`` of the action
``a ~ pi_old(.|s)`` the policy sampled and the human's press ``h``, which was fixed one tick earlier
(the unit delay of :mod:`coadapt_study.learning.human_seam`). On a *human-moved* tick (a press was
added and it changed the action), :class:`CoAdaptivePPO` stores ``a~`` (before the action bounds clip
it) in the rollout buffer instead of ``a``, so GAE and the clipped ratio are those of the action that
produced the reward, with the importance rule :attr:`LearningRule.importance` chooses (``behaviour``,
``recomputed`` or ``decoupled``: :mod:`.rules`). Ticks without a human store what stock PPO stores.

The package is the one copy of SB3's ``collect_rollouts`` (:mod:`.rollout`, with ``DummyVecEnv.step_wait``
without its deep copies) and ``PPO.train`` (:mod:`.update`, with the demonstration terms inside the
loss), run with less Python per tick: the policy's MLPs as ops on their tensors
(:class:`~coadapt_study.ppo.policy.MlpHeads`), the log-probabilities of a rollout computed once at its
end, the buffer's arrays written in place, the update's minibatches indexed from tensors made once.
With no human and no demonstration term it is stock PPO bit for bit, under every importance rule
(``tests/ppo/algorithm/test_against_sb3.py``, against SB3's ``PPO`` on the same seed). Its modules are
the only ones that touch SB3's private attributes (``_last_obs``, ``_last_episode_starts``,
``_update_info_buffer``, ``_update_learning_rate``, ``_current_progress_remaining``, ``_n_updates``,
``_excluded_save_params``, the buffer's ``pos``, ``full``, ``generator_ready``, ``buffer_size`` and the
vec env's ``_save_obs``), and it refuses to run on another SB3 than :data:`TESTED_SB3_VERSION` or on a
configuration it does not implement (:func:`check_supported`), with a one-line
:class:`~coadapt_study.errors.LearningError`.
"""

from __future__ import annotations

from coadapt_study.ppo.algorithm.model import CoAdaptivePPO
from coadapt_study.ppo.algorithm.rollout import EpisodeVecEnv
from coadapt_study.ppo.algorithm.rules import (
    IMPORTANCE_RULES,
    TESTED_SB3_VERSION,
    DemoTerm,
    HumanTicks,
    Importance,
    LearningRule,
    check_supported,
    require_tested_sb3,
)

__all__ = [
    "IMPORTANCE_RULES",
    "TESTED_SB3_VERSION",
    "CoAdaptivePPO",
    "DemoTerm",
    "EpisodeVecEnv",
    "HumanTicks",
    "Importance",
    "LearningRule",
    "check_supported",
    "require_tested_sb3",
]
