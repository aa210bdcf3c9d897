"""The lean PPO update (ppo/update.py) is SB3's ``PPO.train``, bit for bit.

Two trainers with the same seed run the same episodes, one updating with :func:`.update.ppo_update`
(SB3's ``PPO.train`` patched to raise, so the fast path cannot silently fall back on it), the other
with SB3's ``PPO.train`` (``update.applies`` patched to False). Both start from the same state, so
each update sees the same model and buffer; after every update the parameters, their last
gradients, the optimiser's state, the random streams, the buffer, every logged value, the progress
reports and the diagnostics must be exactly equal (no tolerance).
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.ppo import update
from coadapt_study.ppo.coppo import _BUFFER_ARRAYS
from coadapt_study.ppo.training import EpisodeTrainer


def _step_human() -> ScriptedForce:
    return ScriptedForce(lambda t: 40.0 if t > 0.5 else 0.0)


def _refuse(*args, **kwargs):
    raise AssertionError("the fast update fell back on SB3's PPO.train")


def _snapshot(model, progress: list[float], np_before, torch_before) -> dict:
    """Everything an update may change, right after it."""
    policy = model.policy
    buf = model.rollout_buffer
    return {
        "params": {k: v.clone() for k, v in policy.state_dict().items()},
        "grads": [None if p.grad is None else p.grad.clone() for p in policy.parameters()],
        "optimizer": copy.deepcopy(policy.optimizer.state_dict()),
        "np_before": np_before,
        "np_after": np.random.get_state(),
        "torch_before": torch_before,
        "torch_after": th.get_rng_state(),
        "logged": dict(model.logger.name_to_value),
        "n_updates": model._n_updates,
        "buffer": {k: getattr(buf, k).copy() for k in _BUFFER_ARRAYS},
        "buffer_state": (buf.buffer_size, buf.pos, buf.full, buf.generator_ready),
        "progress": list(progress),
        "demo_updates": getattr(model, "_demo_updates", None),
        "diagnostics": list(model.update_log),
        "training_mode": policy.training,
    }


def _train(protocol, task, human, fast, configure=None, episodes=2, seed=7) -> list[dict]:
    """Train ``episodes`` episodes; a snapshot after every update (fast: ppo_update, else SB3's)."""
    trainer = EpisodeTrainer(protocol, task, seed=seed, human=human() if human else None)
    model = trainer.model
    if configure is not None:
        configure(model)
    progress: list[float] = []
    trainer.update_progress = progress.append
    snapshots: list[dict] = []
    original = model.train

    def train() -> None:
        progress.clear()
        np_before, torch_before = np.random.get_state(), th.get_rng_state()
        original()
        snapshots.append(_snapshot(model, progress, np_before, torch_before))

    model.train = train  # type: ignore[method-assign]
    with pytest.MonkeyPatch.context() as mp:
        if fast:
            assert update.applies(model)
            mp.setattr(PPO, "train", _refuse)
        else:
            mp.setattr(update, "applies", lambda model: False)
        for _ in range(episodes):
            trainer.train_episode()
    assert len(snapshots) == episodes
    return snapshots


def _same_value(a, b) -> bool:
    if type(a) is not type(b):
        return False
    if isinstance(a, th.Tensor):
        return a.dtype == b.dtype and a.shape == b.shape and th.equal(a, b)
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same_value(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same_value(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float | np.floating) and math.isnan(a):
        return math.isnan(b)
    return a == b


def _assert_same(fast: list[dict], sb3: list[dict]) -> None:
    for i, (a, b) in enumerate(zip(fast, sb3, strict=True)):
        assert a.keys() == b.keys()
        for key in a:
            if key == "diagnostics":  # frozen dataclasses, NaN where a kind of tick is missing
                assert len(a[key]) == len(b[key])
                for p, q in zip(a[key], b[key], strict=True):
                    assert _same_value(list(dataclasses.astuple(p)), list(dataclasses.astuple(q))), (i, key)
                continue
            if key == "logged":
                for name in b[key]:
                    assert _same_value(a[key].get(name), b[key][name]), (i, key, name)
            assert _same_value(a[key], b[key]), (i, key)


def _assert_streams(snapshots: list[dict], model_epochs: int = 10) -> None:
    """numpy's stream moved by one permutation of the rollout per epoch; torch's was not touched."""
    for s in snapshots:
        assert th.equal(s["torch_before"], s["torch_after"])
        np.random.set_state(s["np_before"])
        for _ in range(model_epochs):
            np.random.permutation(s["buffer_state"][0])
        assert _same_value(list(np.random.get_state()), list(s["np_after"]))


@pytest.mark.parametrize("human", [False, True], ids=["alone", "human"])
@pytest.mark.parametrize("task", [1, 3])
def test_the_update_equals_sb3s_train(protocol, task, human):
    fast = _train(protocol, task, _step_human if human else None, fast=True)
    sb3 = _train(protocol, task, _step_human if human else None, fast=False)
    _assert_same(fast, sb3)
    _assert_streams(fast, protocol.learning.ppo.n_epochs)
    first = fast[0]
    n = first["buffer_state"][0]
    steps = protocol.learning.ppo.n_epochs * math.ceil(n / protocol.learning.ppo.batch_size)
    assert len(first["progress"]) == steps and first["progress"][-1] == 1.0
    assert first["logged"]["train/n_updates"] == protocol.learning.ppo.n_epochs
    for name in ("entropy_loss", "policy_gradient_loss", "value_loss", "approx_kl", "clip_fraction", "loss"):
        assert np.isfinite(first["logged"][f"train/{name}"]), name
    # the update really moved the policy (the comparison is not between two untouched nets)
    assert any(not th.equal(fast[1]["params"][k], first["params"][k]) for k in first["params"])


def test_the_update_with_dapg_and_diagnostics_equals_sb3s_train(protocol):
    def configure(model) -> None:
        model.demo_weight = (0.1, 0.95)
        model.record_diagnostics = True

    fast = _train(protocol, 1, _step_human, fast=True, configure=configure)
    sb3 = _train(protocol, 1, _step_human, fast=False, configure=configure)
    assert fast[0]["demo_updates"] == 1 and fast[0]["diagnostics"][0].human_ticks > 100
    _assert_same(fast, sb3)


@pytest.mark.parametrize("diverge_at", [20, 51, 137])
def test_the_update_on_a_terminated_episodes_short_buffer_equals_sb3s_train(
    protocol, diverge_at, diverging_at
):
    """The simulation diverges at agent tick ``diverge_at`` of the first episode: a short buffer (one
    minibatch; a last minibatch of one step, which SB3 does not normalise; a short last minibatch)."""

    def run(fast: bool) -> list[dict]:
        with diverging_at(diverge_at):
            return _train(protocol, 1, _step_human, fast=fast)

    fast, sb3 = run(True), run(False)
    assert fast[0]["buffer_state"][0] == diverge_at and fast[1]["buffer_state"][0] > diverge_at
    _assert_same(fast, sb3)
    _assert_streams(fast, protocol.learning.ppo.n_epochs)


@pytest.mark.parametrize(
    "configure",
    [
        lambda m: setattr(m, "clip_range_vf", lambda _: 0.2),
        lambda m: setattr(m, "target_kl", 0.01),
    ],
    ids=["clip_range_vf", "target_kl"],
)
def test_a_configuration_it_does_not_reproduce_takes_sb3s_train(protocol, configure):
    trainer = EpisodeTrainer(protocol, 1, seed=0)
    assert update.applies(trainer.model)
    configure(trainer.model)
    assert not update.applies(trainer.model)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(PPO, "train", _refuse)
        with pytest.raises(AssertionError, match="fell back"):
            trainer.train_episode()
