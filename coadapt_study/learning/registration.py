"""Register ``coadapt/Task1-v0`` .. ``coadapt/Task3-v0`` with gymnasium (done on package import)."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = {1: "coadapt/Task1-v0", 2: "coadapt/Task2-v0", 3: "coadapt/Task3-v0"}


def register_envs() -> None:
    """Idempotent registration; the env module is only imported by ``gym.make``."""
    for task, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id, entry_point="coadapt_study.learning.env:CoAdaptEnv", kwargs={"task": task}
            )
