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
        (["devices", "--test", "--seconds", "inf"], ["devices", "'--seconds'", "3600"]),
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


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["baseline", "--task", "1", "--episodes", "1", "--seed", "0", "--out", "{tmp}/bl",
          "--tensorboard", "/dev/null/tb"], "--tensorboard /dev/null/tb: /dev/null is a file, not a folder"),
        (["retrain", "--participant", "P01", "--task", "1", "--data", "{tmp}/p", "--tensorboard", "{tmp}/f"],
         "--tensorboard {tmp}/f: is a file, not a folder"),
        (["power", "--pool", "2", "--n", "2", "--out", "{tmp}/f"], "--out {tmp}/f: is a file, not a folder"),
        (["compare", "--task", "1", "--arms", "ppo_only", "--units", "1", "--cap", "1", "--out", "{tmp}/c",
          "--tensorboard", "{tmp}/f"], "--tensorboard {tmp}/f: is a file, not a folder"),
        (["simulate", "--cohort", "1", "--out", "{tmp}/s", "--tensorboard", "{tmp}/f/tb"],
         "--tensorboard {tmp}/f/tb: {tmp}/f is a file, not a folder"),
    ],
    ids=lambda a: a[0] if isinstance(a, list) else None,
)  # fmt: skip
def test_an_output_under_a_file_is_one_line_not_a_traceback(capsys, tmp_path, argv, needle) -> None:
    # each was a NotADirectoryError traceback from deep in the run
    (tmp_path / "f").write_text("x")
    before = sorted(tmp_path.rglob("*"))
    assert main([a.replace("{tmp}", str(tmp_path)) for a in argv]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert lines == [f"error: {needle.replace('{tmp}', str(tmp_path))}"]
    assert sorted(tmp_path.rglob("*")) == before
