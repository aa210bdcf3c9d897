"""`coadapt run`: whole synthetic sessions, consent, refusals, and every file against the contract."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.recording.readers import read_episodes, read_events, read_manifest, read_questionnaires
from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    QUESTIONNAIRE_COLUMNS,
    REGISTRY_COLUMNS,
    step_columns,
)

runner = CliRunner()


def _run(*args: str):
    return runner.invoke(app, ["run", *args])


def test_whole_synthetic_participant_runs_and_every_file_matches_the_contract(tmp_path, short_protocol):
    data = tmp_path / "participants"
    res = _run(
        "--participant",
        "P01",
        "--device",
        "synthetic",
        "--data",
        str(data),
        "--protocol",
        str(short_protocol),
    )
    assert res.exit_code == 0, res.output
    folder = data / "P01"
    episodes = pd.read_csv(folder / "episodes.csv")
    assert list(episodes.columns) == EPISODE_COLUMNS
    assert set(episodes["task"]) == {1, 2}  # task 3 is for selected participants only
    for task in (1, 2):
        rows = episodes[episodes["task"] == task]
        assert (rows["phase"] == "test").sum() == 1
        human = rows[rows["phase"] == "human"]
        assert 1 <= len(human) <= (3 if task == 1 else 2)
        assert list(human["episode"]) == list(range(1, len(human) + 1))
    for _, row in episodes.iterrows():
        steps = pd.read_parquet(folder / "steps" / f"task{row.task}_{row.phase}_ep{row.episode:03d}.parquet")
        env = CoAdaptEnv(int(row.task), load_protocol(short_protocol))
        n_obs, n_act = env.observation_space.shape[0], env.action_space.shape[0]
        sizes = {"obs": n_obs, "action_ai": n_act, "action_exec": n_act, "q": 7, "qd": 7}
        assert list(steps.columns) == step_columns(sizes)
        assert len(steps) == row.steps == 50  # 1 s at 50 Hz
        assert (steps["participant"] == "P01").all()
    versions = read_manifest(folder)["versions"]
    libraries = {"python", "numpy", "mujoco", "pin", "torch", "stable-baselines3", "gymnasium", "pygame-ce"}
    assert libraries <= set(versions)
    import frictionless

    report = frictionless.validate(str(folder / "datapackage.json"))
    assert report.valid, report.flatten(["rowNumber", "fieldName", "type", "note"])
    q = pd.read_csv(folder / "questionnaires.csv")
    assert list(q.columns) == QUESTIONNAIRE_COLUMNS
    assert {"pre", "post_task2"} <= set(q["questionnaire"])
    reg = pd.read_csv(data / "participants.csv")
    assert list(reg.columns) == REGISTRY_COLUMNS and reg.loc[0, "status"] == "completed"
    manifest = json.loads((folder / "manifest.json").read_text())
    for key in (
        "protocol",
        "protocol_sha256",
        "package_version",
        "git_commit",
        "seeds",
        "device",
        "condition",
        "started_at",
        "ended_at",
    ):
        assert key in manifest, key
    # every block trains from the session's seed, as the PPO-only baseline of that seed does (paired)
    seeds = manifest["seeds"]
    assert {k: v for k, v in seeds.items() if k.startswith("task")} and set(seeds.values()) == {seeds["base"]}
    assert manifest["transport"] == "local"  # a web session's manifest says "web" (tests/serve)
    events = [json.loads(line) for line in (folder / "events.jsonl").read_text().splitlines()]
    names = [e["event"] for e in events]
    assert names[0] == "session_started" and names[1] == "consent"
    assert names.index("consent") < names.index("block_started")
    # the readers accept everything
    read_manifest(folder), read_episodes(folder), read_questionnaires(folder), read_events(folder)
    # one checkpoint per human episode
    human = episodes[episodes["phase"] == "human"]
    for _, row in human.iterrows():
        assert (folder / "models" / f"task{row.task}_ep{row.episode:03d}.zip").is_file()


def test_task_three_runs_when_asked_for(tmp_path, short_protocol):
    data = tmp_path / "participants"
    res = _run("--participant", "P02", "--task", "3", "--data", str(data), "--protocol", str(short_protocol))
    assert res.exit_code == 0, res.output
    eps = pd.read_csv(data / "P02" / "episodes.csv")
    assert set(eps["task"]) == {3}
    steps = pd.read_parquet(data / "P02" / "steps" / "task3_human_ep001.parquet")
    assert steps["f_ai_x_n"].abs().sum() > 0  # 6-D actions


def test_consent_refused_records_nothing(tmp_path, short_protocol):
    data = tmp_path / "participants"
    answers = tmp_path / "answers.yaml"
    answers.write_text(yaml.safe_dump({"consent": {"given": "no"}}))
    res = _run(
        "--participant",
        "P03",
        "--data",
        str(data),
        "--protocol",
        str(short_protocol),
        "--answers",
        str(answers),
    )
    assert res.exit_code == 3
    assert "consent" in res.stderr and "nothing was recorded" in res.stderr
    assert not (data / "P03").exists()
    assert not (data / "participants.csv").exists()


def test_consent_refused_at_the_terminal_records_nothing(tmp_path, short_protocol):
    data = tmp_path / "participants"
    script = tmp_path / "force.csv"
    script.write_text("t_s,force_n\n0,0\n")
    res = runner.invoke(
        app,
        ["run", "--participant", "P04", "--device", f"scripted:{script}", "--data", str(data),
         "--protocol", str(short_protocol)],
        input="maybe\nno\n",
    )  # fmt: skip
    assert res.exit_code == 3, res.output
    assert not (data / "P04").exists()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--participant", "X1"], "X1"),
        (["--participant", "P01", "--device", "joystick9"], "joystick9"),
        (["--participant", "P01", "--protocol", "/nonexistent/p.yaml"], "/nonexistent/p.yaml"),
        (["--participant", "P01", "--task", "2", "--resume"], "P01"),
    ],
)
def test_bad_input_is_one_line_naming_the_value_and_writes_nothing(tmp_path, short_protocol, args, needle):
    data = tmp_path / "participants"
    if "--protocol" not in args:
        args = [*args, "--protocol", str(short_protocol)]
    res = _run(*args, "--data", str(data))
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0]
    assert not data.exists() or not any(data.iterdir())


def test_a_second_run_of_the_same_task_refuses_without_resume(tmp_path, short_protocol):
    data = tmp_path / "participants"
    base = ["--participant", "P05", "--task", "1", "--data", str(data), "--protocol", str(short_protocol)]
    assert _run(*base).exit_code == 0
    before = {p: p.read_bytes() for p in (data / "P05").rglob("*") if p.is_file()}
    res = _run(*base)
    assert res.exit_code == 2 and "--resume" in res.stderr
    after = {p: p.read_bytes() for p in (data / "P05").rglob("*") if p.is_file()}
    assert before == after
    # another task of the same participant is a new session, not a refusal
    res2 = _run("--participant", "P05", "--task", "2", "--data", str(data), "--protocol", str(short_protocol))
    assert res2.exit_code == 0, res2.output
    eps = pd.read_csv(data / "P05" / "episodes.csv")
    assert set(eps["session"]) == {1, 2}
