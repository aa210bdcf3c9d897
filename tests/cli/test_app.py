"""The command line's conventions: a bare --version flag, an example on every command's help page that
parses, and ``python -m coadapt_study`` as ``coadapt``."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys

import pytest
import typer

from coadapt_study import __version__
from coadapt_study.cli.app import app, main


def _commands(command=None, path=("coadapt",)):
    """(path, click command) of the root and of every command and group under it."""
    command = command or typer.main.get_command(app)
    yield path, command
    for name, sub in getattr(command, "commands", {}).items():
        yield from _commands(sub, (*path, name))


COMMANDS = [path for path, _ in _commands()]


def _parse(args: list[str]):
    """Parse ``coadapt ARGS`` down to the last command, as click would, without running anything (the
    groups take no options of their own: a group's first word names the command below it)."""
    command = typer.main.get_command(app)
    ctx = typer._click.Context(command, info_name="coadapt")
    while hasattr(command, "commands"):
        name, *args = args
        command = command.commands[name]
        ctx = (
            command.make_context(name, list(args), parent=ctx)
            if not hasattr(command, "commands")
            else typer._click.Context(command, info_name=name, parent=ctx)
        )
    return command, ctx


def test_the_version_flag_shows_no_bool_metavar(capsys):
    assert main(["--help"]) == 0
    (line,) = [ln for ln in capsys.readouterr().out.splitlines() if "--version" in ln]
    assert "<bool>" not in line and "Print the version and exit." in line


@pytest.mark.parametrize("path", COMMANDS[1:], ids=" ".join)
def test_every_command_help_has_an_example_that_parses(path, capsys):
    command = dict(_commands())[path]
    assert command.epilog and command.epilog.startswith("Example: "), path
    example = command.epilog.removeprefix("Example: ")
    assert main([*path[1:], "--help"]) == 0
    shown = " ".join(capsys.readouterr().out.split())  # the help page, rewrapped
    assert f"Example: {example}" in shown
    words = shlex.split(example)
    words = words[: words.index(">")] if ">" in words else words  # the command, not the shell's redirect
    assert words[: len(path)] == list(path)  # the example is of this command (or, for a group, of one below)
    parsed, ctx = _parse(words[1:])
    assert not hasattr(parsed, "commands") and ctx.params is not None


def test_an_example_with_an_unknown_option_would_not_parse():
    with pytest.raises(typer._click.exceptions.NoSuchOption):
        _parse(["run", "--participant", "P01", "--no-such-option"])


def _module(tmp_path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "COLUMNS": "100"}
    command = [sys.executable, "-m", "coadapt_study", *args]
    return subprocess.run(command, capture_output=True, text=True, env=env, cwd=tmp_path, check=False)


def test_python_dash_m_is_the_coadapt_command(tmp_path):
    version = _module(tmp_path, "--version")
    assert (version.returncode, version.stdout.strip()) == (0, f"coadapt-study {__version__}")
    bad = _module(tmp_path, "run", "--participant", "P01", "--task", "7")
    assert bad.returncode == 2
    assert bad.stderr.startswith("error: coadapt run: Invalid value for '--task'"), bad.stderr
    helped = _module(tmp_path, "--help")
    assert helped.returncode == 0 and "Usage: coadapt [OPTIONS] COMMAND" in helped.stdout
