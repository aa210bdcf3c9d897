"""The docs' share tables are measured, not written by hand."""

from __future__ import annotations

import pytest

from coadapt_study.errors import ProtocolError
from coadapt_study.regime.share_table import parse_shares, share_markdown


def test_the_tables_hold_the_measured_share_and_say_what_is_not_reachable(protocol):
    text = share_markdown(protocol, tasks=(1,), shares=(0.2,))
    lines = text.splitlines()
    assert lines[0].startswith("| task | z_offset_m | P* (N) |")
    row = lines[2].split(" | ")
    assert row[0] == "| 1" and row[1] == "0.4375" and abs(float(row[4]) - 0.94) < 0.01
    assert row[5].startswith("0.29")
    assert any(line.startswith("| 0.2 | 1 | not reachable | – | it needs z_offset_m ≈ 1.") for line in lines)


def test_the_share_option_reads_numbers_and_names_one_that_is_not():
    assert parse_shares("0.3, 1,1.5") == (0.3, 1.0, 1.5)
    with pytest.raises(ProtocolError, match=r"^--share: 'half' is not a number$"):
        parse_shares("0.3,half")
