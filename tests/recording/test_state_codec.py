"""A state file is JSON plus arrays: it round-trips what a checkpoint holds and builds nothing it was not
allowed to (recording/state_codec.py)."""

from __future__ import annotations

import io
import json
import pickle
import random
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import torch as th

from coadapt_study.errors import RecordingError
from coadapt_study.recording.state_codec import STATE_MEMBER, class_table, decode_state, encode_state


@dataclass(slots=True)
class Part:
    rng: np.random.Generator
    values: list[float]


class Touch:
    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


def test_random_states_round_trip_exactly() -> None:
    np.random.seed(3)
    random.seed(4)
    env = np.random.default_rng(5)
    tree = {
        "torch": th.get_rng_state().numpy(),
        "numpy": np.random.get_state(),
        "random": random.getstate(),
        "env": env.bit_generator.state,
        "episodes_trained": 7,
        "nan": float("nan"),
        "f32": np.float32(0.1),
        "blob": b"\x00\xff",
        3: (None, {1, 2}, frozenset({"a"})),
    }
    back = decode_state(encode_state(tree), "s")
    np.testing.assert_array_equal(back["torch"], tree["torch"])
    assert back["numpy"][0] == "MT19937" and isinstance(back["numpy"], tuple)
    np.testing.assert_array_equal(back["numpy"][1], tree["numpy"][1])
    assert back["numpy"][2:] == tree["numpy"][2:]
    assert back["random"] == tree["random"] and back["env"] == tree["env"]
    assert np.isnan(back["nan"]) and type(back["f32"]) is np.float32 and back["f32"] == tree["f32"]
    assert back["blob"] == b"\x00\xff" and back[3] == tree[3]
    random.setstate(back["random"])  # the restored states are accepted by their libraries
    np.random.set_state(back["numpy"])
    th.set_rng_state(th.as_tensor(back["torch"], dtype=th.uint8))


def test_objects_of_allowed_classes_come_back_sharing_what_they_shared() -> None:
    rng = np.random.default_rng(1)
    rng.random(3)
    shared = [1.0, 2.0]
    tree = [Part(rng, shared), Part(rng, shared)]
    classes = class_table([Part])
    a, b = decode_state(encode_state(tree, classes), "s", classes)
    assert a.rng is b.rng and a.values is b.values
    assert a.rng.random() == rng.random()


def test_an_object_of_a_class_not_allowed_is_neither_saved_nor_built() -> None:
    with pytest.raises(RecordingError, match=r"class .*Part is not one this state may hold"):
        encode_state({"p": Part(np.random.default_rng(0), [])})
    blob = encode_state(Part(np.random.default_rng(0), []), class_table([Part]))
    with pytest.raises(RecordingError, match=r"^f: names class '.*Part', which this state may not hold"):
        decode_state(blob, "f")


def test_a_pickle_or_an_object_array_is_refused_and_runs_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    with pytest.raises(RecordingError, match=r"^f: not a state file"):
        decode_state(pickle.dumps(Touch(marker)), "f")
    buf = io.BytesIO()
    body = np.frombuffer(json.dumps({"$": "array", "id": 0, "member": "a0"}).encode(), dtype=np.uint8)
    np.savez(buf, **{STATE_MEMBER: body, "a0": np.array([Touch(marker)], dtype=object)})
    with pytest.raises(RecordingError, match=r"^f: not a state file \(ValueError: Object arrays"):
        decode_state(buf.getvalue(), "f")
    assert not marker.exists()


@pytest.mark.parametrize(
    "tree",
    [{"$": "ref", "id": 5}, {"$": "nope"}, {"a": 1}, {"$": "generator", "id": 0, "bits": "os", "state": {}}],
)
def test_a_malformed_tree_is_refused_by_name(tree) -> None:
    buf = io.BytesIO()
    np.savez(buf, **{STATE_MEMBER: np.frombuffer(json.dumps(tree).encode(), dtype=np.uint8)})
    with pytest.raises(RecordingError, match=r"^f: "):
        decode_state(buf.getvalue(), "f")
