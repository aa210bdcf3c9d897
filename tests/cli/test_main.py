"""The console entry point: Click's usage errors become one line naming the option and the value."""

from __future__ import annotations

import pytest

from coadapt_study.cli.app import main


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["run", "--participant", "P01", "--task", "7"], ["run", "'--task'", "'7'"]),
        (
            ["baseline", "--task", "1", "--episodes", "abc", "--seed", "0"],
            ["baseline", "'--episodes'", "'abc'"],
        ),
        (["run", "--bogus"], ["run", "--bogus"]),
        (["run"], ["run", "--participant"]),
        (["simulat"], ["simulat"]),
    ],
)
def test_a_usage_error_is_one_line_naming_the_option_and_value(capsys, argv, needles) -> None:
    assert main(argv) == 2
    out = capsys.readouterr()
    lines = [ln for ln in out.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), out.err
    for needle in needles:
        assert needle in lines[0]
    assert out.out == ""


def test_help_and_no_arguments_print_help_and_succeed(capsys) -> None:
    assert main(["--help"]) == 0
    assert "Usage" in capsys.readouterr().out
    assert main([]) == 0
    assert "run" in capsys.readouterr().out


def test_version_prints_the_package_version(capsys) -> None:
    from coadapt_study import __version__

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"coadapt-study {__version__}"
