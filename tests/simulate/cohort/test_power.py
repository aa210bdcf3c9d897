"""`coadapt power`: a pool simulated through the session path once, reused, and resampled."""

from __future__ import annotations

import pandas as pd
from typer.testing import CliRunner

from coadapt_study.analysis.power import POWER_COLUMNS
from coadapt_study.cli.app import app
from coadapt_study.simulate.cohort.pool import POOL_FILE, pool_folder

runner = CliRunner()


def test_power_writes_power_csv_and_reuses_the_pool(tmp_path, tiny_protocol):
    out = tmp_path / "power"
    # 4 per condition in 2 pools of 2: one fresh cohort of 2 per pool (a pool under 10 x n)
    args = ["power", "--pool", "4", "--pools", "2", "--n", "2", "--resamples", "3", "--workers", "1",
            "--protocol", str(tiny_protocol), "--out", str(out)]  # fmt: skip
    first = runner.invoke(app, args)
    assert first.exit_code == 0, first.output
    assert "8 simulated" in first.output
    table = pd.read_csv(out / "power.csv")
    assert list(table.columns) == POWER_COLUMNS
    assert set(table["n"]) == {2} and set(table["pools"]) == {2} and set(table["draw"]) == {"fresh"}
    assert set(table["cohorts"]) == {2} and set(table["source"]) <= {"simulation", "persona_model"}
    assert set(table["rule"]) == {"behaviour"}  # the tiny protocol's learning.coadaptive.importance
    pools = pd.read_csv(out / "power_pools.csv")
    assert sorted(set(pools["pool"])) == [0, 1] and set(pools["cohorts"]) == {1}
    assert table["power"].between(0, 1).all() and (table["ci_low"] <= table["ci_high"]).all()
    assert {"Fisher's exact test", "Wilcoxon signed-rank (first vs last dominance)"} <= set(table["test"])
    report = (out / "power.md").read_text(encoding="utf-8")
    assert "only as good as that model" in report
    assert (out / "power.png").is_file() and (out / "power.pdf").is_file()
    assert "between pools" in report and "fresh (disjoint participants)" in report
    registry = pd.read_csv(pool_folder(out, 4, 0) / "participants" / "participants.csv")
    assert sorted(registry["condition"]) == ["vibrotactile_visual"] * 4 + ["visual"] * 4
    assert (registry["status"] == "completed").all()

    again = runner.invoke(app, args)
    assert again.exit_code == 0, again.output
    assert "reused" in again.output
    pd.testing.assert_frame_equal(pd.read_csv(out / "power.csv"), table)


def test_power_refuses_bad_cohort_sizes(tmp_path, capsys):
    from coadapt_study.cli.app import main

    assert main(["power", "--pool", "1", "--n", "2,x", "--out", str(tmp_path / "p")]) == 2
    assert "'2,x': expected comma-separated integers" in capsys.readouterr().err
    assert main(["power", "--pool", "1", "--n", "1", "--out", str(tmp_path / "p")]) == 2
    assert "'1': cohort sizes must be within 2..999" in capsys.readouterr().err
    assert main(["power", "--pool", "5", "--pools", "2", "--n", "3", "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err
    assert "--n 3: --pool 5 split into --pools 2 leaves 2 per condition in a pool" in err
    assert "use --pool 6 or more (60 for resampled cohorts)" in err
    assert not (tmp_path / "p").exists()


def test_bench_power_projects_a_pool_of_40_per_condition(tiny_protocol):
    import json

    res = runner.invoke(app, ["bench", "power", "--json", "--workers", "2", "--protocol", str(tiny_protocol)])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    assert obj["participant_minutes"] > 0 and obj["conditions"] == 2
    expected = 40 * obj["conditions"] * obj["participant_minutes"] / obj["workers"]
    assert abs(obj["projected_min_pool40"] - expected) <= 0.01 + 0.01 * expected
    assert obj["met"] == (obj["projected_min_pool40"] <= obj["goal_min"])


def test_power_names_a_torn_pool_record_in_one_line(tmp_path, capsys):
    from coadapt_study.cli.app import main

    out = tmp_path / "p"
    folder = pool_folder(out, 2, 0)
    folder.mkdir(parents=True)
    for torn in (b'{"pool_per_condition": 1, "se', b"\x89PNG\r\n\x1a\n\x00\xff"):
        (folder / POOL_FILE).write_bytes(torn)
        assert main(["power", "--pool", "2", "--pools", "1", "--n", "2", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert f"{folder / POOL_FILE}: unreadable pool record" in err
