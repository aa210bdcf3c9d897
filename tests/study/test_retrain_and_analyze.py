"""`coadapt retrain` continues a participant's model without touching the human phase; `coadapt analyze`
reads what a real (short) synthetic session and a baseline recorded."""

from __future__ import annotations

import hashlib
import json

import pandas as pd
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.recording.records import RUN_CURVE_COLUMNS
from coadapt_study.testing.protocols import write_scripted_device, write_short_protocol

runner = CliRunner()


def _hashes(folder):
    return {
        p.relative_to(folder): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in folder.rglob("*")
        if p.is_file() and "retrain" not in p.parts
    }


def test_retrain_leaves_the_human_phase_byte_identical_and_analyze_reads_it_all(tmp_path, short_protocol):
    data = tmp_path / "participants"
    common = ["--data", str(data), "--protocol", str(short_protocol)]
    for pid in ("P01", "P02"):
        res = runner.invoke(app, ["run", "--participant", pid, "--device", "synthetic", *common])
        assert res.exit_code == 0, res.output
    before = _hashes(data / "P01")
    res = runner.invoke(
        app, ["retrain", "--participant", "P01", "--task", "2", "--episodes", "3", *common, "--json"]
    )
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["kind"] == "retrain" and summary["episodes"] == 3
    human_eps = pd.read_csv(data / "P01" / "episodes.csv").query("task == 2 and phase == 'human'")
    assert summary["prior_episodes"] == len(human_eps)
    for endpoint in ("episodes_to_first_success", "episodes_to_sustained_success"):
        if summary[endpoint] is not None:
            assert summary[f"total_{endpoint}"] == summary["prior_episodes"] + summary[endpoint]
        else:
            assert summary[f"total_{endpoint}"] is None
    run = data / "P01" / "retrain" / "task2" / "s0"
    assert list(pd.read_csv(run / "learning_curve.csv").columns) == RUN_CURVE_COLUMNS
    assert _hashes(data / "P01") == before
    # a second retrain with the same seed would overwrite: refused
    again = runner.invoke(app, ["retrain", "--participant", "P01", "--task", "2", "--episodes", "2", *common])
    assert again.exit_code == 2 and "not empty" in again.stderr

    baseline = tmp_path / "runs"
    res = runner.invoke(
        app, ["baseline", "--task", "1", "--episodes", "3", "--seed", "0", "--out", str(baseline / "T1-s0"),
              "--protocol", str(short_protocol)],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    out = tmp_path / "analysis"
    res = runner.invoke(app, ["analyze", "--data", str(data), "--baseline", str(baseline), "--out", str(out)])
    assert res.exit_code == 0, res.output
    report = (out / "report.md").read_text()
    for name in (
        "likert.csv",
        "dominance.csv",
        "outcomes.csv",
        "dominance_task1.png",
        "curves_task1.png",
        "force_error_task1.png",
        "curves_task2.png",
    ):
        assert (out / name).is_file(), name
    outcomes = pd.read_csv(out / "outcomes.csv")
    assert {"P01", "P02"} <= set(outcomes["participant"])
    assert "retrain" in report.lower()


def test_retrain_passes_over_torn_checkpoints_and_names_the_models_folder_when_none_loads(tmp_path):
    protocol = write_short_protocol(tmp_path / "protocols", episodes=(3, 1, 1))
    device, answers = write_scripted_device(tmp_path)  # a constant press: never ends the task early
    data = tmp_path / "participants"
    common = ["--data", str(data), "--protocol", str(protocol)]
    res = runner.invoke(
        app,
        [
            "run",
            "--participant",
            "P01",
            "--task",
            "1",
            "--device",
            device,
            "--answers",
            str(answers),
            *common,
        ],
    )
    assert res.exit_code == 0, res.output
    models = data / "P01" / "models"
    zips = sorted(models.glob("*.zip"))
    assert len(zips) == 3
    zips[-1].write_bytes(zips[-1].read_bytes()[:100])  # the last checkpoint torn
    res = runner.invoke(app, ["retrain", "--participant", "P01", "--task", "1", "--episodes", "1", "--json",
                              "--seed", "1", *common])  # fmt: skip
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["prior_episodes"] == 2  # the model of episode 2 was continued
    for z in zips:
        z.write_bytes(b"PK\x03\x04 not a checkpoint")
    for state in models.glob("*.state.npz"):
        state.write_bytes(b"junk")
    res = runner.invoke(app, ["retrain", "--participant", "P01", "--task", "1", "--episodes", "1",
                              "--seed", "2", *common])  # fmt: skip
    assert res.exit_code == 2 and "Traceback" not in res.output
    (line,) = res.stderr.splitlines()
    assert line.startswith(f"error: {models}: no loadable checkpoint of task 1 (")
    assert not (data / "P01" / "retrain" / "task1" / "s2").exists()
