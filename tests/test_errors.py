"""The error root's message helpers: a user's value shown escaped and truncated, a message on one line."""

from __future__ import annotations

from coadapt_study.errors import one_line, shown


def test_a_long_value_is_cut_and_its_length_given() -> None:
    text = shown("9" * 5000)
    assert text.startswith("'999") and text.endswith("... (5002 characters)") and len(text) < 90


def test_control_characters_and_line_breaks_are_escaped() -> None:
    assert shown("P0\x00\n\x1b[31m") == "'P0\\x00\\n\\x1b[31m'"
    assert shown(["a\nb"]) == "['a\\nb']"


def test_a_short_printable_value_is_shown_as_it_is() -> None:
    assert shown("P01") == "'P01'" and shown(3.5) == "3.5" and shown("é") == "'é'"


def test_one_line_joins_lines_and_spaces() -> None:
    assert one_line("a\n  b\tc\n") == "a b c"
