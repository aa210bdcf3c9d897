"""``coadapt analyze`` and ``coadapt bench analyze`` on local Typer apps."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from coadapt_study.bench.analyze import bench_analyze
from coadapt_study.cli import bench as cli_bench
from coadapt_study.cli.analyze import register
from tests.support.cli import app_with


def test_analyze_prints_the_report_path(fresh_cohort, tmp_path):
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app_with(register),
        [
            "analyze",
            "--data",
            str(fresh_cohort.data),
            "--baseline",
            str(fresh_cohort.baseline),
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    assert f"report: {out / 'report.md'}" in result.output
    assert "2 participant(s)" in result.output
    assert (out / "report.md").is_file()


def test_missing_data_folder_exits_2_with_one_line(tmp_path):
    result = CliRunner().invoke(
        app_with(register), ["analyze", "--data", str(tmp_path / "nope"), "--out", str(tmp_path / "o")]
    )
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "nope" in lines[0]


def test_bench_returns_timing_and_size(monkeypatch):
    monkeypatch.setattr("coadapt_study.bench.analyze.REPEATS", 1)
    report = bench_analyze(participants=2, tasks=1, episodes=2)
    assert report["seconds"] > 0
    assert (report["participants"], report["episodes_per_task"]) == (2, 2)
    assert report["files"] > 2 * 3


def test_bench_command_prints_one_json_object(monkeypatch):
    monkeypatch.setattr("coadapt_study.bench.analyze.REPEATS", 1)
    argv = ["bench", "analyze", "--participants", "1", "--tasks", "1", "--episodes", "2", "--json"]
    result = CliRunner().invoke(app_with(cli_bench.register), argv)
    assert result.exit_code == 0, result.output
    payload = json.loads(result.stdout)
    assert {"seconds", "participants", "episodes_per_task", "files"} <= set(payload)
