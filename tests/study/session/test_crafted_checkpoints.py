"""A participant folder handed over by someone else runs no code: a crafted checkpoint state or model zip,
with or without an integrity record forged to match, is refused by name by ``coadapt run --resume`` and by
``coadapt retrain``, and a folder of the pickle format is refused in one line (study/session/resume.py,
study/retrain.py, recording/integrity.py, ppo/checkpoint_load.py)."""

from __future__ import annotations

import base64
import io
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.recording import recorder as recorder_module
from coadapt_study.recording.integrity import record_path, seal
from coadapt_study.recording.state_codec import STATE_MEMBER
from coadapt_study.testing.protocols import write_short_protocol

runner = CliRunner()
PID = "P09"
VICTIM = "task1_ep002"  # the last completed episode's checkpoint: the one a resume and a retrain load


class Touch:
    """Unpickling this creates ``path`` (a crafted file would run ``os.system`` the same way)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


class Stop(BaseException):
    """The session dies after episode 2's row: a resume loads episode 2's checkpoint."""


@pytest.fixture(scope="module")
def stopped(tmp_path_factory) -> tuple[Path, Path]:
    """A task-1 session of the synthetic participant stopped after two of four episodes."""
    from coadapt_study.study.session.run import SessionOptions, run_session
    from coadapt_study.study.terminal import Terminal

    root = tmp_path_factory.mktemp("stopped")
    protocol = write_short_protocol(root / "protocols", episodes=(4, 1, 1))
    real = recorder_module.append_line

    def append(path, line, **kwargs):
        real(path, line, **kwargs)
        if Path(path).name == "episodes.csv" and ",1,human,2," in line:
            raise Stop

    recorder_module.append_line = append
    try:
        with pytest.raises(Stop):
            opts = SessionOptions(participant=PID, task=1, protocol_path=protocol, device="synthetic",
                                  data=root / "participants", seed=3, display=False)  # fmt: skip
            run_session(opts, Terminal(echo=False))
    finally:
        recorder_module.append_line = real
    return protocol, root / "participants"


def _copy(stopped: tuple[Path, Path], tmp_path: Path) -> tuple[Path, Path]:
    protocol, data = stopped
    shutil.copytree(data, tmp_path / "participants")
    return protocol, tmp_path / "participants" / PID / "models"


def _crafted_state(marker: Path) -> bytes:
    """A state file laid out as ours, whose array member is a pickled object."""
    buf = io.BytesIO()
    body = json.dumps({"$": "dict", "id": 0, "items": [["rng", {"$": "array", "id": 1, "member": "a0"}]]})
    np.savez(buf, **{STATE_MEMBER: np.frombuffer(body.encode(), np.uint8), "a0": np.array([Touch(marker)])})
    return buf.getvalue()


def _crafted_zip(original: bytes, marker: Path) -> bytes:
    """The real checkpoint with one cloudpickled SB3 entry replaced by code."""
    src = zipfile.ZipFile(io.BytesIO(original))
    entries = json.loads(src.read("data"))
    entries["ep_info_buffer"][":serialized:"] = base64.b64encode(pickle.dumps(Touch(marker))).decode()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as out:
        for info in src.infolist():
            out.writestr(info, json.dumps(entries) if info.filename == "data" else src.read(info))
    return buf.getvalue()


def _plant(models: Path, kind: str, forged: bool, marker: Path) -> Path:
    victim = models / (f"{VICTIM}.state.npz" if kind == "state" else f"{VICTIM}.zip")
    crafted = _crafted_state(marker) if kind == "state" else _crafted_zip(victim.read_bytes(), marker)
    victim.write_bytes(crafted)
    if forged:  # the record rewritten to match: only the loader stands between the file and the machine
        record_path(victim).unlink()
        seal(victim)
    return victim


def test_the_crafted_payloads_do_run_when_unpickled(tmp_path: Path) -> None:
    """The files below are really dangerous: unpickled, they create the marker."""
    marker = tmp_path / "ran"
    with np.load(io.BytesIO(_crafted_state(marker)), allow_pickle=True) as npz:
        npz["a0"]
    assert marker.exists()


def _resume(protocol: Path, data: Path):
    args = ["--participant", PID, "--task", "1", "--device", "synthetic", "--seed", "3"]
    return runner.invoke(app, ["run", *args, "--data", str(data), "--protocol", str(protocol), "--resume"])


def _retrain(protocol: Path, data: Path):
    return runner.invoke(app, ["retrain", "--participant", PID, "--task", "1", "--episodes", "1",
                               "--data", str(data), "--protocol", str(protocol)])  # fmt: skip


@pytest.mark.parametrize("forged", [False, True], ids=["record-kept", "record-forged"])
@pytest.mark.parametrize("kind", ["state", "zip"])
def test_a_crafted_checkpoint_is_refused_by_name_on_resume_and_runs_nothing(stopped, tmp_path, kind, forged):
    protocol, models = _copy(stopped, tmp_path)
    marker = tmp_path / "ran"
    victim = _plant(models, kind, forged, marker)
    res = _resume(protocol, models.parent.parent)
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    (line,) = res.stderr.splitlines()
    assert victim.name in line, line
    assert not marker.exists()


@pytest.mark.parametrize("forged", [False, True], ids=["record-kept", "record-forged"])
def test_a_crafted_model_zip_is_refused_by_name_by_retrain_and_runs_nothing(stopped, tmp_path, forged):
    protocol, models = _copy(stopped, tmp_path)
    marker = tmp_path / "ran"
    victim = _plant(models, "zip", forged, marker)
    res = _retrain(protocol, models.parent.parent)
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    (line,) = res.stderr.splitlines()
    assert victim.name in line, line
    assert not marker.exists() and not (models.parent / "retrain" / "task1").exists()


def test_retrain_never_reads_a_crafted_state_file(stopped, tmp_path) -> None:
    """retrain continues the model alone: the state beside it is not opened, so nothing in it runs."""
    protocol, models = _copy(stopped, tmp_path)
    marker = tmp_path / "ran"
    _plant(models, "state", True, marker)
    res = _retrain(protocol, models.parent.parent)
    assert res.exit_code == 0, res.output
    assert not marker.exists()


@pytest.mark.parametrize("command", ["resume", "retrain"])
def test_a_folder_of_pickled_states_is_refused_in_one_line_and_nothing_is_unpickled(
    stopped, tmp_path, command
):
    protocol, models = _copy(stopped, tmp_path)
    marker = tmp_path / "ran"
    old = models / f"{VICTIM}.state.pkl"
    old.write_bytes(pickle.dumps({"device": Touch(marker)}))
    res = (_resume if command == "resume" else _retrain)(protocol, models.parent.parent)
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    (line,) = res.stderr.splitlines()
    assert old.name in line and "no longer reads" in line
    assert not marker.exists()


def test_retrain_past_a_torn_last_checkpoint_warns_naming_it(stopped, tmp_path) -> None:
    protocol, models = _copy(stopped, tmp_path)
    victim = models / f"{VICTIM}.zip"
    victim.write_bytes(victim.read_bytes()[:200])  # a cut copy
    res = runner.invoke(app, ["retrain", "--participant", PID, "--task", "1", "--episodes", "1", "--json",
                              "--data", str(models.parent.parent), "--protocol", str(protocol)])  # fmt: skip
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["prior_episodes"] == 1
    warnings = [line for line in res.stderr.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and victim.name in warnings[0] and "cut short" in warnings[0]
    assert "retraining from task1_ep001.zip instead" in warnings[0]
