"""``comparison.md``: the direction and whether the data can tell, in words, with the table's numbers."""

from __future__ import annotations

import io

import pandas as pd

from coadapt_study.analysis.comparison.arm_stats import comparison_stats
from coadapt_study.analysis.comparison.report import comparison_markdown

FAST = [2, 3, 3, 4, 5, 5, 6, 7, 8, 9]
SLOW = [10, 14, 20, 22, 25, 31, None, 38, None, None]


def _markdown(frame: pd.DataFrame, caps=40, **kw) -> str:
    stats = comparison_stats(frame, caps, n_boot=300, **kw)
    text = io.StringIO()
    stats.to_csv(text, index=False)  # the report reads the table as written to comparison_stats.csv
    return comparison_markdown(frame, pd.read_csv(io.StringIO(text.getvalue())), caps, **kw)


def test_a_clear_difference_is_reported_as_one_the_data_can_tell(frame_of):
    text = _markdown(frame_of({"ppo_only": SLOW, "coadaptive": FAST, "disturbance": SLOW[::-1]}))
    lines = text.splitlines()
    assert lines[0] == "# Arm comparison: episodes to success"
    assert "## `episodes_to_first_success`: episodes until the first successful test" in lines
    assert "Every number in this section is of `episodes_to_first_success`." in lines
    assert "### Task 1" in lines and "Caps (episodes): ppo_only 40, coadaptive 40, disturbance 40." in lines
    coadaptive = next(line for line in lines if line.startswith("- **`coadaptive`**"))
    assert "tended to need fewer episodes than `ppo_only`" in coadaptive
    assert "KM median 5 [" in coadaptive and "against 25 [" in coadaptive
    assert "The data can tell: log-rank p = " in coadaptive
    assert "first in 10, later in 0 and tied in 0 of 10 paired units" in coadaptive
    disturbance = next(line for line in lines if line.startswith("- **`disturbance`**"))
    assert "tended neither way" in disturbance and "The data cannot tell them apart" in disturbance
    assert "| `ppo_only` | 7/10 | 25 [" in text and "(reference)" in text


def test_a_slower_arm_and_a_median_not_reached_are_said_as_such(frame_of):
    text = _markdown(frame_of({"ppo_only": FAST, "dapg": [None] * 9 + [30]}))
    dapg = next(line for line in text.splitlines() if line.startswith("- **`dapg`**"))
    assert "tended to need more episodes than `ppo_only`" in dapg
    assert "KM median not reached (> 40)" in dapg and "The data can tell" in dapg


def test_without_the_reference_arm_the_report_says_nothing_can_be_compared(frame_of):
    text = _markdown(frame_of({"coadaptive": FAST, "dapg": SLOW}))
    assert "No `ppo_only` runs in task 1: no arm can be compared with it." in text


def test_another_reference_arm_can_be_chosen(frame_of):
    text = _markdown(frame_of({"ppo_only": SLOW, "coadaptive": FAST}), reference="coadaptive")
    assert "- **`ppo_only`** tended to need more episodes than `coadaptive`" in text


def test_arms_where_nothing_succeeded_are_said_to_tell_nothing(frame_of):
    text = _markdown(frame_of({"ppo_only": [None, None], "dapg": [None, None], "coadaptive": [2, 4]}))
    assert "- **`dapg`**: neither it nor `ppo_only` succeeded in any unit (2 and 2 units)" in text
    coadaptive = next(line for line in text.splitlines() if line.startswith("- **`coadaptive`**"))
    assert (
        "not run: not run" not in coadaptive and "KM median 2 [2, 4] against not reached (> 40)" in coadaptive
    )


def test_each_endpoint_has_its_own_section_with_its_own_numbers(frame_of):
    sustained = {
        "ppo_only": [None if v is None or v > 30 else v + 6 for v in SLOW],
        "coadaptive": [v + 2 for v in FAST],
    }
    frame = frame_of({"ppo_only": SLOW, "coadaptive": FAST}, sustained=sustained).assign(sustain_tests=2)
    text = _markdown(frame)
    first_at = text.index("## `episodes_to_first_success`: episodes until the first successful test")
    sustained_at = text.index(
        "## `episodes_to_sustained_success`: episodes until the first of 3 consecutive successful tests"
    )
    assert first_at < sustained_at and "`learning.evaluation.sustain_tests` = 2" in text
    first, later = text[first_at:sustained_at], text[sustained_at:]
    assert "KM median 5 [" in first and "against 25 [" in first
    assert "KM median 7 [" in later and "against 31 [" in later and "KM median 5 [" not in later
