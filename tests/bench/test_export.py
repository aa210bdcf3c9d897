"""bench/export.py: the export benchmark counts what it exported and measures it."""

from __future__ import annotations

import json

from coadapt_study.bench.export import bench_export
from coadapt_study.cli.app import main


def test_bench_export_reports_the_exported_episodes_and_their_size():
    result = bench_export(participants=2, tasks=2, episodes=3, steps=20)
    assert (result["datasets"], result["episodes"], result["steps"]) == (2, 12, 240)
    assert result["episodes_per_s"] > 0 and result["steps_per_s"] > 0
    assert result["dataset_mb"] > 0 and result["bytes_per_step"] > 0 and result["recorded_steps_mb"] > 0


def test_bench_export_prints_one_json_object(capsys):
    assert main(["bench", "export", "--participants", "1", "--tasks", "1", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["participants"] == 1 and result["episodes"] == 10  # the protocol's Task-1 block limit
