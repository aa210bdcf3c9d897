"""The demonstrations of the demonstration terms: every human-moved tick so far, kept across updates.

A tick's demonstration is its observation and the executed (superposed) action, normalised to the action
space. :class:`Demonstrations` keeps them in rollout order and splits them, at every epoch of an
update, into as many chunks as the epoch has minibatches, so each epoch sees every demonstration once
and each minibatch a share proportional to the demonstrations' count (DAPG's ``sum over all samples
/ N``; :mod:`.algorithm`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch as th


@dataclass(slots=True)
class Demonstrations:
    """Observations (N, obs dim) and executed actions (N, action dim) of the human-moved ticks so far,
    float32, and ``updates``: the updates made with a demonstration term (DAPG's ``k``)."""

    observations: list[np.ndarray] = field(default_factory=list)
    actions: list[np.ndarray] = field(default_factory=list)
    updates: int = 0

    def __len__(self) -> int:
        return sum(len(a) for a in self.actions)

    def add(self, observations: np.ndarray, executed: np.ndarray, human: np.ndarray) -> None:
        """Keep the rows of one rollout (steps, dim) where ``human`` (steps,) is True."""
        mask = np.asarray(human, dtype=bool)
        if mask.any():
            self.observations.append(np.asarray(observations, dtype=np.float32)[mask].copy())
            self.actions.append(np.asarray(executed, dtype=np.float32)[mask].copy())

    def chunks(self, n: int, key: tuple[int, ...]) -> list[tuple[th.Tensor, th.Tensor]]:
        """The demonstrations in a random order split into ``n`` chunks (sizes differ by at most one).

        The order is drawn from its own generator seeded by ``key`` (the model's seed and its update
        count), so the global random streams that PPO's own minibatches draw from are not touched."""
        obs = np.concatenate(self.observations)
        act = np.concatenate(self.actions)
        order = np.random.default_rng(list(key)).permutation(len(obs))
        return [(th.from_numpy(obs[i]), th.from_numpy(act[i])) for i in np.array_split(order, n)]
