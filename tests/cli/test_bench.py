"""`coadapt bench control --json` prints one JSON object with the documented keys (no timing asserts)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from coadapt_study.cli.app import app


def test_bench_control_prints_one_json_object():
    res = CliRunner().invoke(app, ["bench", "control", "--json", "--batches", "3", "--first-step-runs", "1"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    for key in ("mj_step_us", "tick_us", "ratio", "real_time_factor"):
        assert obj[key] > 0
    assert abs(obj["ratio"] - obj["tick_us"] / obj["mj_step_us"]) < 0.01
    assert obj["contact_force_n"] > 0  # measured in contact
    assert obj["first_step_runs"] == 1
    assert obj["first_step_cold_s"] > 0 and obj["first_step_warm_s"] > 0
    assert obj["first_step_warm_cache_hits"] >= 1  # the second fresh process loaded the compiled tick


def test_bench_control_can_skip_the_first_step_processes():
    res = CliRunner().invoke(app, ["bench", "control", "--json", "--batches", "3", "--first-step-runs", "0"])
    assert res.exit_code == 0, res.output
    assert "first_step_cold_s" not in json.loads(res.stdout)
