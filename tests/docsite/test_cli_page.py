"""cli_page.py: every command, its options and its example, as --help shows them."""

from __future__ import annotations

from coadapt_study.docsite.cli_page import cli_page, commands


def test_every_command_has_a_section_with_its_options_and_example():
    page = cli_page()
    for path, command, ctx in commands():
        assert f"`{' '.join(path)}`" in page
        for param in command.get_params(ctx):
            if (record := param.get_help_record(ctx)) is not None:
                assert f"| `{record[0]}` |" in page
        if command.epilog:
            assert command.epilog.removeprefix("Example: ") in page
    assert "`coadapt export`" in page and "\\[default: synthetic\\]" in page
