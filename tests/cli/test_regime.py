"""``coadapt regime``: the share tables of the regime page, measured on the given tasks and shares."""

from __future__ import annotations

from coadapt_study.cli.app import main


def test_coadapt_regime_prints_the_measured_tables(capsys):
    assert main(["regime", "--task", "1", "--share", "0.2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("| task | z_offset_m | P* (N) |")
    assert "| 0.2 | 1 | not reachable | – | it needs z_offset_m ≈ 1." in out


def test_coadapt_regime_refuses_a_bad_share_in_one_line(capsys):
    assert main(["regime", "--share", "x"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "error: --share: 'x' is not a number"
