"""Every checkpoint file has an integrity record; a torn file is told apart from one that is not the study's,
and no file is read by pickle (recording/integrity.py)."""

from __future__ import annotations

import base64
import io
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.recording.integrity import (
    TornCheckpointError,
    record_path,
    refuse_pickled_states,
    sb3_load_objects,
    seal,
    verified_bytes,
    write_sealed,
)
from coadapt_study.recording.state_codec import encode_state


class Touch:
    """Unpickling this creates ``path``: what a crafted file would do with ``os.system``."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


def model_zip(entries: dict[str, object]) -> bytes:
    """A zip laid out as SB3 saves one: the JSON ``data`` member and the policy."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("data", json.dumps(entries))
        zf.writestr("policy.pth", b"weights" * 100)
    return buf.getvalue()


def serialized(obj: object) -> dict[str, str]:
    """An SB3 ``data`` entry holding ``obj`` cloudpickled (SB3's layout)."""
    return {":type:": "x", ":serialized:": base64.b64encode(pickle.dumps(obj)).decode()}


def test_a_sealed_file_verifies_and_its_record_names_it(tmp_path: Path) -> None:
    path = write_sealed(tmp_path / "task1_ep001.state.npz", encode_state({"rng": 1}))
    record = json.loads(record_path(path).read_text())
    assert record["file"] == path.name and record["bytes"] == path.stat().st_size
    assert verified_bytes(path) == path.read_bytes()


def test_a_file_without_a_record_is_torn(tmp_path: Path) -> None:
    path = tmp_path / "task1_ep001.zip"
    path.write_bytes(model_zip({}))
    with pytest.raises(TornCheckpointError, match=r"task1_ep001\.zip: no integrity record"):
        verified_bytes(path)


def test_a_cut_file_is_torn_and_a_whole_other_file_is_refused_by_name(tmp_path: Path) -> None:
    path = tmp_path / "task1_ep001.zip"
    data = model_zip({"n_steps": 200})
    path.write_bytes(data)
    seal(path)
    for size in (10, len(data) // 2, len(data) - 1):
        path.write_bytes(data[:size])
        with pytest.raises(TornCheckpointError, match="cut short"):
            verified_bytes(path)
    for other in (model_zip({"n": 1}), data + b"x", model_zip({"n_steps": 201})):
        path.write_bytes(other)
        with pytest.raises(RecordingError, match=r"task1_ep001\.zip: its SHA-256 does not match") as info:
            verified_bytes(path)
        assert not isinstance(info.value, TornCheckpointError)
        assert "\n" not in str(info.value)


def test_a_record_that_is_not_one_is_refused(tmp_path: Path) -> None:
    path = write_sealed(tmp_path / "task1_ep001.state.npz", encode_state({}))
    record_path(path).write_text('{"file": "task9_ep009.zip", "sha256": "0", "bytes": 1}')
    with pytest.raises(RecordingError, match=r"not an integrity record of task1_ep001\.state\.npz"):
        verified_bytes(path)


def test_a_pickled_state_folder_is_refused_in_one_line_without_unpickling(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    (tmp_path / "task1_ep001.state.pkl").write_bytes(pickle.dumps(Touch(marker)))
    with pytest.raises(RecordingError, match=r"task1_ep001\.state\.pkl: a pickled checkpoint state") as info:
        refuse_pickled_states(tmp_path)
    assert "no longer reads" in str(info.value) and "\n" not in str(info.value)
    assert not marker.exists()


def test_sb3_entries_are_supplied_or_read_as_plain_arrays_and_deques(tmp_path: Path) -> None:
    import collections

    obs = np.arange(5, dtype=np.float32).reshape(1, 5)
    info = collections.deque([{"r": -3.5, "l": 200, "t": 1.25}], maxlen=100)
    data = model_zip(
        {
            "_last_obs": serialized(obs),
            "ep_info_buffer": serialized(info),
            "policy_class": serialized(Touch(tmp_path / "never")),
            "n_steps": 200,
        }
    )
    objects = sb3_load_objects(data, tmp_path / "m.zip", {"policy_class": "mine"})
    assert objects["policy_class"] == "mine"  # supplied: the pickled one is never read
    np.testing.assert_array_equal(objects["_last_obs"], obs)
    assert objects["ep_info_buffer"] == info and objects["ep_info_buffer"].maxlen == 100
    assert "n_steps" not in objects and not (tmp_path / "never").exists()


@pytest.mark.parametrize("payload", ["touch", "object array"])
def test_an_sb3_entry_holding_code_or_objects_is_refused_by_name_and_runs_nothing(tmp_path, payload) -> None:
    marker = tmp_path / "ran"
    crafted = Touch(marker) if payload == "touch" else np.array([Touch(marker)], dtype=object)
    data = model_zip({"ep_success_buffer": serialized(crafted)})
    with pytest.raises(RecordingError, match=r"m\.zip: its entry 'ep_success_buffer' holds a pickled object"):
        sb3_load_objects(data, tmp_path / "m.zip", {})
    assert not marker.exists()
