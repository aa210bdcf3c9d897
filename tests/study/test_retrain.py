"""`coadapt retrain` runs the protocol the participant was recorded with, and says so in a manifest."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.recording.records import MANIFEST_FILE
from coadapt_study.testing.protocols import write_short_protocol

runner = CliRunner()


def test_a_retrain_under_another_protocol_is_refused_unless_on_purpose_and_every_run_has_a_manifest(tmp_path):
    protocol = write_short_protocol(tmp_path / "protocols", episodes=(1, 1, 1))
    data = tmp_path / "participants"
    common = ["--data", str(data), "--protocol", str(protocol)]
    res = runner.invoke(app, ["run", "--participant", "P01", "--task", "1", "--device", "synthetic", *common])
    assert res.exit_code == 0, res.output
    retrain = ["retrain", "--participant", "P01", "--task", "1", "--episodes", "1", *common]
    other = ["--set", "tasks.task1.reference_force_n=60"]
    res = runner.invoke(app, [*retrain, *other])
    assert res.exit_code == 2 and "Traceback" not in res.output
    (line,) = res.stderr.splitlines()
    assert "not the protocol P01 was recorded with" in line and "tasks.task1.reference_force_n" in line
    assert "--other-protocol" in line
    assert not (data / "P01" / "retrain").exists()

    res = runner.invoke(app, [*retrain, "--seed", "0"])
    assert res.exit_code == 0, res.output
    manifest = json.loads((data / "P01" / "retrain" / "task1" / "s0" / MANIFEST_FILE).read_text())
    recorded = json.loads((data / "P01" / MANIFEST_FILE).read_text())
    assert manifest["protocol_sha256"] == recorded["protocol_sha256"] == manifest["recorded_protocol_sha256"]
    assert manifest["other_protocol"] is False and manifest["checkpoint"] == "task1_ep001.zip"

    res = runner.invoke(app, [*retrain, *other, "--other-protocol", "--seed", "1"])
    assert res.exit_code == 0, res.output
    manifest = json.loads((data / "P01" / "retrain" / "task1" / "s1" / MANIFEST_FILE).read_text())
    assert manifest["other_protocol"] is True and manifest["protocol_overrides"] == [other[1]]
    assert manifest["protocol_sha256"] != manifest["recorded_protocol_sha256"] == recorded["protocol_sha256"]
