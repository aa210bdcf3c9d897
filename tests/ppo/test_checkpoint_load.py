"""A checkpoint zip loads only when it matches its integrity record, and loads as SB3 would, with none of
its pickled entries unpickled (ppo/checkpoint_load.py)."""

from __future__ import annotations

import base64
import io
import json
import pickle
import zipfile
from pathlib import Path

import pytest
import torch as th

from coadapt_study.errors import RecordingError
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.recording.integrity import TornCheckpointError, record_path, seal


class Touch:
    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> tuple[Path, EpisodeTrainer]:
    """A model trained one episode, saved and sealed as the recorder does."""
    trainer = EpisodeTrainer(shipped_protocol(), 1, seed=3)
    trainer.train_episode()
    path = tmp_path_factory.mktemp("ckpt") / "task1_ep001.zip"
    trainer.save(path)
    seal(path)
    return path, trainer


def test_a_sealed_checkpoint_loads_the_saved_policy_and_its_counters(saved) -> None:
    path, trainer = saved
    loaded = EpisodeTrainer(shipped_protocol(), 1, seed=3, model_path=path).model
    for key, value in trainer.model.policy.state_dict().items():
        assert th.equal(loaded.policy.state_dict()[key], value), key
    assert loaded.num_timesteps == trainer.model.num_timesteps
    assert loaded._n_updates == trainer.model._n_updates
    assert loaded.clip_range(1.0) == trainer.model.clip_range(1.0)
    assert loaded.lr_schedule(1.0) == trainer.model.lr_schedule(1.0)
    assert type(loaded.policy) is type(trainer.model.policy)


def test_an_unsealed_checkpoint_is_not_loaded(saved, tmp_path) -> None:
    path, _ = saved
    copy = tmp_path / path.name
    copy.write_bytes(path.read_bytes())
    with pytest.raises(TornCheckpointError, match="no integrity record"):
        EpisodeTrainer(shipped_protocol(), 1, seed=3, model_path=copy)


def test_a_zip_with_code_in_an_entry_is_refused_even_with_a_matching_record(saved, tmp_path) -> None:
    path, _ = saved
    marker = tmp_path / "ran"
    src = zipfile.ZipFile(path)
    entries = json.loads(src.read("data"))
    entries["_last_episode_starts"][":serialized:"] = base64.b64encode(pickle.dumps(Touch(marker))).decode()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as out:
        for info in src.infolist():
            out.writestr(info, json.dumps(entries) if info.filename == "data" else src.read(info))
    crafted = tmp_path / path.name
    crafted.write_bytes(buf.getvalue())
    record_path(crafted).write_text(record_path(path).read_text())  # the genuine file's record
    with pytest.raises(RecordingError, match=r"its SHA-256 does not match"):
        EpisodeTrainer(shipped_protocol(), 1, seed=3, model_path=crafted)
    record_path(crafted).unlink()
    seal(crafted)  # a record forged to match
    with pytest.raises(RecordingError, match=r"its entry '_last_episode_starts' holds a pickled object"):
        EpisodeTrainer(shipped_protocol(), 1, seed=3, model_path=crafted)
    assert not marker.exists()
