"""`coadapt simulate --set` and `coadapt power --set`: the overrides reach every worker process, bad options
are refused before anything is written."""

from __future__ import annotations

import yaml
from typer.testing import CliRunner

from coadapt_study.cli.app import app, main
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.readers import read_episodes, read_manifest
from coadapt_study.seeds import SIMULATION_SEED_MAX
from coadapt_study.simulate.cohort.pool import write_pool_protocol
from coadapt_study.simulate.cohort.runner import SimulationOptions, simulate

runner = CliRunner()


def test_overrides_reach_the_worker_processes(tmp_path, tiny_protocol) -> None:
    sets = (*(f"study.blocks.{i}.max_episodes=1" for i in range(3)), "study.retrain=[]")
    opts = SimulationOptions(cohort=2, protocol_path=tiny_protocol, overrides=sets, out=tmp_path / "sim",
                             workers=2, baselines=False, analyze=False, progress=False)  # fmt: skip
    result = simulate(opts)
    assert not result.failed, result.failed
    source = ProtocolSource.of(tiny_protocol.resolve(), sets)
    for pid in ("P01", "P02"):
        folder = tmp_path / "sim" / "participants" / pid
        manifest = read_manifest(folder)
        assert manifest["protocol_overrides"] == list(sets)
        assert manifest["protocol_sha256"] == source.sha256()
        human = read_episodes(folder).query("phase == 'human'")
        assert set(human.groupby("task")["episode"].max()) == {1}  # the file says 3, 3 and 2
    assert not list((tmp_path / "sim" / "participants").glob("*/retrain"))


def test_simulate_refuses_bad_options_before_writing(tmp_path, tiny_protocol, capsys) -> None:
    out = tmp_path / "sim"
    base = ["simulate", "--protocol", str(tiny_protocol), "--out", str(out)]
    cases = [
        (["--set", "learning.ppo.no_such_field=1"], "learning.ppo.no_such_field"),  # with the arms on
        (["--set", "tasks.task1.reference_force_n=-1", "--arms", "none"], "tasks.task1.reference_force_n"),
        (["--seed", str(SIMULATION_SEED_MAX + 1)], "'--seed'"),
        (["--cohort", "1000"], "'--cohort'"),
        (["--workers", "0"], "'--workers'"),
    ]
    for extra, needle in cases:
        code = main([*base, *extra])
        err = capsys.readouterr().err
        assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, (extra, err)
        assert not out.exists()


def test_the_pool_protocol_is_the_effective_one_with_its_consent_beside_it(tmp_path, tiny_protocol) -> None:
    source = ProtocolSource.of(tiny_protocol, ["tasks.task1.reference_force_n=61"])
    (tmp_path / "pool").mkdir()
    target = write_pool_protocol(source, tmp_path / "pool" / "protocol.yaml", 7)
    data = yaml.safe_load(target.read_text())
    assert data["tasks"]["task1"]["reference_force_n"] == 61
    assert {c["cap"] for c in data["study"]["conditions"]} == {7}
    assert (tmp_path / "pool" / data["study"]["consent"]["file"]).is_file()
    assert "--set tasks.task1.reference_force_n=61" in target.read_text().splitlines()[0]


def test_power_refuses_a_pool_beyond_the_id_range_before_writing(tmp_path, tiny_protocol) -> None:
    out = tmp_path / "power"
    res = runner.invoke(app, ["power", "--pool", "600", "--n", "5", "--out", str(out), "--protocol",
                              str(tiny_protocol), "--set", "learning.ppo.n_epochs=2"])  # fmt: skip
    assert res.exit_code == 2 and "2 conditions x 600 is 1200 participants, not within 1..999" in res.stderr
    assert not out.exists()
