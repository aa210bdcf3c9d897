"""The command-line reference page, generated from the Typer application: every command with its help
text, its options (with their defaults and bounds, as ``--help`` shows them) and its example."""

from __future__ import annotations

from collections.abc import Iterator

import typer
from typer import _click as click

from coadapt_study.cli.app import app


def commands(
    command: click.Command | None = None, path: tuple[str, ...] = ("coadapt",)
) -> Iterator[tuple[tuple[str, ...], click.Command, click.Context]]:
    """(path, command, context) of the root and every command and group under it, in help order."""
    if command is None:
        command = typer.main.get_command(app)
        ctx = click.Context(command, info_name="coadapt")
    else:
        ctx = click.Context(command, info_name=path[-1])
    yield path, command, ctx
    for name, sub in getattr(command, "commands", {}).items():
        yield from commands(sub, (*path, name))


def _cell(text: str) -> str:
    """One table cell: one line, ``|`` escaped, and ``[...]`` (Click's ``[default: x]``) kept literal."""
    text = " ".join(str(text).split())
    for char in "|[]":
        text = text.replace(char, "\\" + char)
    return text


def command_section(path: tuple[str, ...], command: click.Command, ctx: click.Context) -> list[str]:
    """The Markdown lines of one command."""
    level = "#" * min(len(path) + 1, 4)
    lines = [f"{level} `{' '.join(path)}`", ""]
    if command.help:
        lines += [command.help.strip(), ""]
    rows = [record for p in command.get_params(ctx) if (record := p.get_help_record(ctx)) is not None]
    if rows:
        lines += ["| option | meaning |", "|---|---|"]
        lines += [f"| `{_cell(name)}` | {_cell(text)} |" for name, text in rows]
        lines.append("")
    if command.epilog:
        example = command.epilog.removeprefix("Example: ")
        lines += ["Example:", "", "```bash", example, "```", ""]
    return lines


def cli_page() -> str:
    """The Markdown of the command-line reference."""
    out = [
        "# Command line",
        "",
        "Generated from the `coadapt` command at build time (the same text as `coadapt COMMAND --help`). "
        "`python -m coadapt_study` is the same command. Every command prints a one-line error naming the "
        "file, field or value and exits with code 2 on bad input.",
        "",
    ]
    for path, command, ctx in commands():
        out += command_section(path, command, ctx)
    return "\n".join(out)
