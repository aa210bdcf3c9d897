"""spec.py: a JSON EnvSpec that rebuilds the env of a recorded protocol."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest
from gymnasium.envs.registration import EnvSpec

from coadapt_study.errors import ProtocolError
from coadapt_study.learning.spec import make_recorded_env, protocol_from_dump, recorded_env_spec
from coadapt_study.protocol import load_protocol
from coadapt_study.protocol.loader import shipped_protocol


def test_a_json_dump_of_a_protocol_validates_back_to_the_same_protocol():
    protocol = load_protocol()
    dump = json.loads(json.dumps(protocol.model_dump(mode="json")))  # as a manifest holds it
    again = protocol_from_dump(dump)
    assert again.model_dump(mode="json") == dump
    assert again.learning == protocol.learning and again.tasks == protocol.tasks


def test_a_bad_dump_is_a_protocol_error_naming_the_source_and_field():
    dump = load_protocol().model_dump(mode="json")
    dump["learning"]["agent_rate_hz"] = -1
    with pytest.raises(ProtocolError, match=r"^m.json: learning.agent_rate_hz: "):
        protocol_from_dump(dump, source="m.json")


def test_the_spec_survives_json_and_makes_the_recorded_env():
    protocol = load_protocol()
    dump = protocol.model_dump(mode="json")
    dump["tasks"]["task2"]["duration_s"] = 1.0
    spec = EnvSpec.from_json(recorded_env_spec(2, dump).to_json())
    assert spec.id == "coadapt/Task2-v0"
    env = gym.make(spec)
    try:
        assert env.unwrapped.episode_steps == 50 and env.unwrapped.task == 2
    finally:
        env.close()


def test_without_a_protocol_the_env_is_the_registered_ids():
    env, registered = make_recorded_env(1), gym.make("coadapt/Task1-v0").unwrapped
    try:
        assert env.protocol == registered.protocol == shipped_protocol()
        assert env.observation_space == registered.observation_space
    finally:
        env.close()
        registered.close()
