"""``coadapt bench train``: agent steps per second and the projected time of a 600-episode baseline.

Runs in one torch thread, as every simulation job does (``learning.training.single_thread``).
``agent_steps_per_s`` counts a whole training episode (the rollout and its PPO update); the split is
``rollout_s_median`` / ``update_s_median``. Wall-clock medians; ``episode_cpu_s_median`` is the process
CPU time, steadier on a shared machine. ``test_episode_s`` is the median of ``tests`` test episodes
after a warm-up one.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

from coadapt_study.ppo.algorithm import rollout as owned_rollout
from coadapt_study.ppo.evaluation import count_test_episodes
from coadapt_study.ppo.policy import MlpHeads
from coadapt_study.ppo.training import EpisodeTrainer, single_thread
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.protocol.schema import Protocol


def bench_train(
    protocol: Protocol | None = None, task: int = 1, episodes: int = 20, seed: int = 0, tests: int = 5
) -> dict[str, Any]:
    """Train ``episodes`` episodes (updates included) and time them; tests excluded from the rate.

    ``tests``: test episodes timed after the training (after one warm-up test); their median is
    ``test_episode_s``."""
    single_thread()
    proto = protocol or shipped_protocol()
    trainer = EpisodeTrainer(proto, task, seed)
    trainer.train_episode()  # warm-up: kernel compile, torch init
    model = trainer.model
    update = model.train
    update_times: list[float] = []

    def timed_update() -> None:
        t = time.perf_counter()
        update()
        update_times.append(time.perf_counter() - t)

    model.train = timed_update  # type: ignore[method-assign]
    times, cpu = [], []
    try:
        for _ in range(episodes):
            t0, c0 = time.perf_counter(), time.process_time()
            trainer.train_episode()
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
    finally:
        del model.train
    breakdown = _where_time_goes(trainer, max(3, episodes // 4))
    trainer.test()  # warm-up: the test env's first reset
    test_times, test_cpu = [], []
    for _ in range(tests):
        t0, c0 = time.perf_counter(), time.process_time()
        trainer.test()
        test_times.append(time.perf_counter() - t0)
        test_cpu.append(time.process_time() - c0)
    test_s, test_cpu_s = statistics.median(test_times), statistics.median(test_cpu)
    per_ep = statistics.median(times)
    steps = trainer.n_steps
    ev = proto.learning.evaluation
    n_base = proto.learning.baseline.episodes.get(task, 600)
    projected_600 = (600 * per_ep + count_test_episodes(600, ev) * test_s) / 60.0
    return {
        "task": task,
        "episodes": episodes,
        "steps_per_episode": steps,
        "episode_s_median": round(per_ep, 4),
        "episode_cpu_s_median": round(statistics.median(cpu), 4),
        "rollout_s_median": round(
            statistics.median(t - u for t, u in zip(times, update_times, strict=True)), 4
        ),
        "update_s_median": round(statistics.median(update_times), 4),
        "agent_steps_per_s": round(steps / per_ep, 1),
        "episodes_per_min": round(60.0 / per_ep, 1),
        "test_episode_s": round(test_s, 4),
        "test_episode_cpu_s": round(test_cpu_s, 4),
        "projected_min_600": round(projected_600, 2),
        "projected_min_protocol": round(
            (n_base * per_ep + count_test_episodes(n_base, ev) * test_s) / 60.0, 2
        ),
        "protocol_episodes": n_base,
        "breakdown": breakdown,
    }


def _where_time_goes(trainer: EpisodeTrainer, episodes: int) -> dict[str, float]:
    """A profile of ``episodes`` more training episodes: CPU ms per agent tick of the physics (the 1 kHz
    control ticks and MuJoCo steps between two agent ticks), the rest of the env's step, the policy's
    MLP heads in the rollout (:class:`coadapt_study.ppo.policy.MlpHeads`; the sample and the
    log-probabilities count as loop) and the rest of the rollout loop (``loop_other``); and CPU ms of the
    PPO update per episode. Timed by wrapping those calls on this trainer's objects and, for the heads,
    by handing :mod:`coadapt_study.ppo.algorithm.rollout` a subclass of ``MlpHeads`` with a timed
    ``run`` for the duration of the profile (restored after; the update's own heads count as update), so
    the figures add up to the rollout."""
    totals = dict.fromkeys(("physics", "env", "policy", "update"), 0.0)
    in_update = [False]

    def timed(key: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if key == "policy" and in_update[0]:
                return fn(*args, **kwargs)
            c = time.process_time()
            in_update[0] = in_update[0] or key == "update"
            try:
                return fn(*args, **kwargs)
            finally:
                totals[key] += time.process_time() - c
                if key == "update":
                    in_update[0] = False

        return wrapper

    env, model = trainer.env, trainer.model
    patched = [(env.loop, "substeps", "physics"), (env, "step", "env"), (model, "train", "update")]
    for obj, name, key in patched:
        setattr(obj, name, timed(key, getattr(obj, name)))

    class TimedHeads(MlpHeads):
        run = staticmethod(timed("policy", MlpHeads.run))

    owned_rollout.MlpHeads = TimedHeads  # type: ignore[misc]
    c0, ticks = time.process_time(), 0
    try:
        for _ in range(episodes):
            ticks += len(trainer.train_episode().trace)
    finally:
        for obj, name, _ in patched:
            delattr(obj, name)
        owned_rollout.MlpHeads = MlpHeads  # type: ignore[misc]
    total = time.process_time() - c0
    rollout = total - totals["update"]
    per_tick = {
        "physics_ms_per_tick": totals["physics"],
        "env_other_ms_per_tick": totals["env"] - totals["physics"],
        "policy_forward_ms_per_tick": totals["policy"],
        "loop_other_ms_per_tick": rollout - totals["env"] - totals["policy"],
    }
    out = {k: round(1000.0 * v / ticks, 4) for k, v in per_tick.items()}
    out["update_ms_per_episode"] = round(1000.0 * totals["update"] / episodes, 2)
    out["episodes"] = episodes
    return out
