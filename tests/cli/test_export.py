"""``coadapt export``: a thin command over export_minari; its errors are one line with exit code 2."""

from __future__ import annotations

import pytest

from coadapt_study.cli import export
from coadapt_study.cli.app import main
from tests.export.conftest import record_synthetic_session


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    return record_synthetic_session(tmp_path_factory.mktemp("recorded"))


def test_export_writes_the_datasets_and_says_where(recorded, tmp_path, capsys):
    out = tmp_path / "datasets"
    code = main(
        ["export", "--format", "minari", "--data", str(recorded), "--phases", "human,test", "--out", str(out)]
    )
    assert code == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "coadapt/Task1/human-test-v0: 4 episodes, 200 steps"
    assert lines[1] == "coadapt/Task2/human-test-v0: 3 episodes, 150 steps"
    assert lines[2].startswith("7 episodes in 2 dataset(s), ") and f"MINARI_DATASETS_PATH={out}" in lines[2]
    assert (out / "coadapt" / "Task2" / "human-test-v0" / "data" / "metadata.json").is_file()


def test_bad_requests_are_one_line_errors(recorded, tmp_path, capsys):
    out = tmp_path / "datasets"
    for args, needle in (
        (["--participants", "P09"], "error: participant P09: not recorded in"),
        (["--phases", "probe"], "error: phase probe: no recorded episodes for P01"),
        (["--format", "lerobot"], "export: Invalid value for '--format'"),
    ):
        assert main(["export", "--data", str(recorded), "--out", str(out), *args]) == 2
        err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert len(err) == 1 and err[0].startswith("error: ") and needle in err[0], err
    assert not out.exists()


def test_a_missing_minari_package_is_named_with_the_extra(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(export.importlib.util, "find_spec", lambda name: None)
    assert main(["export", "--data", str(tmp_path), "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "error: --format minari: the 'minari' package is not installed (pip install 'coadapt-study[export]')"
    )
