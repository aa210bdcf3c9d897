"""The PPO-only baseline run folder and `coadapt baseline`."""

from __future__ import annotations

import json

import pandas as pd
from stable_baselines3 import PPO
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.success import episodes_to_first_success, episodes_to_sustained_success
from coadapt_study.recording.records import RUN_CURVE_COLUMNS, RUN_SUMMARY_KEYS, step_columns


def test_cli_baseline_writes_a_complete_run_folder(tmp_path):
    out = tmp_path / "T1-s0"
    res = CliRunner().invoke(
        app, ["baseline", "--task", "1", "--episodes", "4", "--seed", "0", "--out", str(out), "--json"]
    )
    assert res.exit_code == 0, res.output
    curve = pd.read_csv(out / "learning_curve.csv")
    assert list(curve.columns) == RUN_CURVE_COLUMNS and list(curve["episode"]) == [1, 2, 3, 4]
    assert curve["test_mae_n"].notna().sum() == 4  # a test after every episode for the first 100
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == set(RUN_SUMMARY_KEYS)
    assert summary["episodes"] == 4 and summary["kind"] == "baseline"
    tests = [(int(e), bool(ok)) for e, ok in zip(curve["episode"], curve["success"], strict=True)]
    assert summary["sustain_tests"] == 2  # the shipped protocol's
    assert summary["episodes_to_first_success"] == episodes_to_first_success(tests)
    assert summary["episodes_to_sustained_success"] == episodes_to_sustained_success(tests, 2)
    assert summary["total_episodes_to_first_success"] == summary["episodes_to_first_success"]  # no prior
    env = CoAdaptEnv(1)
    n_obs, n_act = env.observation_space.shape[0], env.action_space.shape[0]
    sizes = {"obs": n_obs, "action_ai": n_act, "action_exec": n_act, "q": 7, "qd": 7}
    assert list(pd.read_parquet(out / "test_trace.parquet").columns) == step_columns(sizes)
    model = PPO.load(out / "model.zip", device="cpu")
    assert model.n_steps == 200
    # never overwritten
    again = CliRunner().invoke(app, ["baseline", "--episodes", "2", "--out", str(out)])
    assert again.exit_code == 2 and "not empty" in again.stderr


def test_cli_bench_train_prints_the_projection():
    res = CliRunner().invoke(app, ["bench", "train", "--episodes", "2", "--json"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    assert obj["projected_min_600"] > 0 and obj["agent_steps_per_s"] > 0 and obj["episodes_per_min"] > 0
    # the split: a training episode is its rollout plus its update; CPU time is measured too
    assert obj["rollout_s_median"] > 0 and obj["update_s_median"] > 0
    assert obj["episode_cpu_s_median"] > 0 and obj["test_episode_cpu_s"] > 0
