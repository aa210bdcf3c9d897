"""``--tensorboard DIR``: a one-line error without the package; SB3's logger wired into every run kind.

The ``tensorboard`` package is not in the test venv, so the wiring is tested with SB3's ``csv`` format
written through the same folder logic (``tensorboard.FORMATS`` patched).
"""

from __future__ import annotations

import importlib.util

import pandas as pd
import pytest
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.ppo import tensorboard
from coadapt_study.protocol.loader import default_protocol_path
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.simulate.cohort.runner import Simulation, SimulationOptions
from coadapt_study.simulate.comparison.run import ArmJob, run_arm

absent = pytest.mark.skipif(
    importlib.util.find_spec("tensorboard") is not None, reason="the tensorboard package is installed"
)


@absent
@pytest.mark.parametrize(
    "args",
    [
        ["baseline", "--episodes", "2"],
        ["retrain", "--participant", "P01", "--task", "1"],
        ["simulate", "--cohort", "1"],
    ],
    ids=["baseline", "retrain", "simulate"],
)
def test_without_the_package_each_command_stops_with_one_line_before_running(tmp_path, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    logs = tmp_path / "tb"
    res = CliRunner().invoke(app, [*args, "--tensorboard", str(logs)])
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "'tensorboard' package is not installed" in lines[0] and "coadapt-study[tensorboard]" in lines[0]
    assert str(logs) in lines[0]
    assert list(tmp_path.iterdir()) == []  # nothing ran: no run folder, no log folder


def test_baseline_logs_ppo_statistics_per_run_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(tensorboard, "FORMATS", ("csv",))
    logs = tmp_path / "tb"
    res = CliRunner().invoke(
        app, ["baseline", "--episodes", "3", "--seeds", "0,1", "--out", str(tmp_path / "runs"),
              "--tensorboard", str(logs), "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in logs.iterdir()) == ["T1-s0", "T1-s1"]
    progress = pd.read_csv(logs / "T1-s0" / "progress.csv")
    # one row per episode after the first update (SB3 dumps before each update: 3 episodes, 3 dumps)
    assert len(progress) == 3
    assert progress["time/total_timesteps"].tolist() == [200, 400, 600]
    assert progress["train/clip_fraction"].notna().sum() == 2  # the updates of episodes 1 and 2
    assert progress["train/std"].dropna().gt(0).all()


def test_an_arm_run_logs_to_its_own_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(tensorboard, "FORMATS", ("csv",))
    job = ArmJob("ppo_only", 1, "P01", 0, 2, ProtocolSource.of(None), tensorboard=tmp_path / "tb")
    run_arm(job)
    progress = pd.read_csv(tmp_path / "tb" / "arm-ppo_only-T1-P01" / "progress.csv")
    assert len(progress) == 2 and progress["train/clip_fraction"].notna().sum() == 1


def test_simulate_passes_the_folder_to_its_baseline_retrain_and_arm_jobs(tmp_path):
    logs = tmp_path / "tb"
    opts = SimulationOptions(
        cohort=2, protocol_path=default_protocol_path(), out=tmp_path / "sim", progress=False,
        arms=("ppo_only", "coadaptive"), tensorboard=logs,
    )  # fmt: skip
    sim = Simulation(opts)
    baselines = sim._baseline_jobs()
    assert baselines and all(j.tensorboard == logs for j in baselines)
    sim.data.mkdir(parents=True)
    sim._assign_conditions()
    arms = sim._arm_jobs()
    assert {j.arm for j in arms} == {"ppo_only", "coadaptive"} and all(j.tensorboard == logs for j in arms)
    assert all(j.tensorboard is None for j in Simulation(SimulationOptions(cohort=1))._baseline_jobs())


def test_the_tensorboard_format_is_refused_without_the_package_but_csv_is_not(tmp_path):
    if importlib.util.find_spec("tensorboard") is None:
        with pytest.raises(tensorboard.TensorboardError, match="not installed"):
            tensorboard.training_logger(tmp_path, "run")
        assert not (tmp_path / "run").exists()
    log = tensorboard.training_logger(tmp_path, "run", ("csv",))
    log.record("x", 1.0)
    log.dump(1)
    log.close()
    assert pd.read_csv(tmp_path / "run" / "progress.csv")["x"].tolist() == [1.0]


def test_an_arm_run_with_a_participant_logs_what_its_importance_rule_did(tmp_path, monkeypatch):
    monkeypatch.setattr(tensorboard, "FORMATS", ("csv",))
    job = ArmJob("coadaptive_decoupled", 1, "P01", 0, 2, ProtocolSource.of(None), tensorboard=tmp_path / "tb")
    outcome = run_arm(job)
    progress = pd.read_csv(tmp_path / "tb" / "arm-coadaptive_decoupled-T1-P01" / "progress.csv")
    logged = progress["coadaptive/r0_q50"].dropna().tolist()
    assert logged == [outcome.diagnostics[0]["r0_q50"]]  # the first update's, dumped before the second
    assert {"coadaptive/zero_gradient_share_human", "coadaptive/approx_kl_first_step"} <= set(
        progress.columns
    )
