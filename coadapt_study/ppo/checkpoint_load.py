"""Loading a participant's checkpoint zip so that nothing in the file can run: verified, then unpickled
nowhere.

The zip's bytes are read once and checked against their integrity record
(:func:`~coadapt_study.recording.integrity.verified_bytes`), and SB3 loads exactly those bytes. SB3 keeps
some attributes in a zip's ``data`` member cloudpickled; every one of them is handed to SB3's ``load`` as a
``custom_objects`` entry, so SB3 deserialises none: the policy and rollout-buffer classes, the spaces and
the clip range are the ones a fresh model of this protocol and env has (:func:`~.training.make_model`),
the learning-rate schedule is rebuilt by SB3 from the saved number, and the arrays and deques (the last
observation, the episode-info buffers) are read by an unpickler that resolves nothing else
(:func:`~coadapt_study.recording.integrity.sb3_load_objects`). The network weights are ``.pth`` members,
which SB3 reads with ``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import io
from pathlib import Path

from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.vec_env import VecEnv

from coadapt_study.ppo.algorithm import CoAdaptivePPO
from coadapt_study.protocol.schema import Protocol
from coadapt_study.recording.integrity import sb3_load_objects, verified_bytes


def load_checkpoint(path: Path, env: VecEnv, protocol: Protocol) -> CoAdaptivePPO:
    """The model of checkpoint zip ``path`` on ``env``; RecordingError naming the file when it does not
    match its integrity record or holds a pickled object other than an array or a deque."""
    data = verified_bytes(Path(path))
    supplied = {
        "policy_class": CoAdaptivePPO.policy_aliases["MlpPolicy"],
        "rollout_buffer_class": RolloutBuffer,
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        "clip_range": protocol.learning.ppo.clip_range,
        "lr_schedule": None,  # SB3's _setup_model rebuilds it from the saved learning_rate
    }
    objects = sb3_load_objects(data, Path(path), supplied)
    return CoAdaptivePPO.load(io.BytesIO(data), env=env, device="cpu", custom_objects=objects)
