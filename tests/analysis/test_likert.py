"""Likert shares on hand-built questionnaires whose percentages are known exactly."""

from __future__ import annotations

import numpy as np
import pandas as pd
from hypothesis import given
from hypothesis import strategies as st

from coadapt_study.analysis.api import analyze
from coadapt_study.analysis.likert import agreement_sentences, group_agreement, likert_table, shares
from coadapt_study.analysis.loading import load_study

from .conftest import POST_ID

VALUES = [1, 2, 3, 3, 4, 4, 4, 5, 5, 5]  # 20 % disagree, 20 % neutral, 60 % agree


def _ten_participants(make_root, extra=None):
    spec = {}
    for i, value in enumerate(VALUES):
        answers = [
            (POST_ID, "vib_intuitive", str(value)),
            (POST_ID, "vib_helpful", "5"),
            ("pre", "prior_joystick_use", "1"),
        ]
        answers += (extra or {}).get(i, [])
        spec[f"P{i + 1:02d}"] = {
            "condition": "vibrotactile_visual" if i < 5 else "visual",
            "answers": answers,
        }
    return make_root(spec)


def test_shares_of_ten_answers_are_exact():
    assert shares(np.array(VALUES)) == {
        "n": 10,
        "disagree_pct": 20.0,
        "neutral_pct": 20.0,
        "agree_pct": 60.0,
        "mean": 3.6,
    }


@given(st.lists(st.integers(1, 5), min_size=1, max_size=200))
def test_shares_sum_to_one_hundred(values):
    s = shares(np.array(values))
    assert s["n"] == len(values)
    assert abs(s["disagree_pct"] + s["neutral_pct"] + s["agree_pct"] - 100.0) < 1e-9


def test_shares_of_no_answers_are_nan_not_an_error():
    s = shares(np.array([], dtype=int))
    assert s["n"] == 0 and np.isnan(s["agree_pct"])


def test_table_per_condition_and_pooled(make_root):
    study = load_study(_ten_participants(make_root))
    table = likert_table(study.post_answers, study.items, ["vibrotactile_visual", "visual"])
    row = table.set_index(["item", "condition"]).loc[("vib_intuitive", "all")]
    assert (row["n"], row["disagree_pct"], row["neutral_pct"], row["agree_pct"]) == (10, 20.0, 20.0, 60.0)
    vib = table.set_index(["item", "condition"]).loc[("vib_intuitive", "vibrotactile_visual")]
    assert (vib["disagree_pct"], vib["neutral_pct"], vib["agree_pct"]) == (40.0, 40.0, 20.0)  # 1,2,3,3,4
    vis = table.set_index(["item", "condition"]).loc[("vib_intuitive", "visual")]
    assert vis["agree_pct"] == 100.0  # 4,4,5,5,5
    assert set(table.columns) >= {
        "item",
        "group",
        "text",
        "condition",
        "n",
        "disagree_pct",
        "neutral_pct",
        "agree_pct",
    }


def test_pre_questionnaire_answers_are_not_counted(make_root):
    study = load_study(_ten_participants(make_root))
    table = likert_table(study.post_answers, study.items, [])
    assert "prior_joystick_use" not in set(table["item"])


def test_sentences_use_the_papers_wording(make_root):
    study = load_study(_ten_participants(make_root))
    table = likert_table(study.post_answers, study.items, ["vibrotactile_visual", "visual"])
    text = " ".join(agreement_sentences(table, group_agreement(table)))
    assert "60 % agreed that vibrotactile feedback was intuitive (n = 10)" in text
    # feedback group: vib_intuitive 60 %, vib_helpful 100 % -> mean 80 % (items nobody answered left out)
    assert "On average 80 % agreed with the feedback items." in text


def test_out_of_range_value_is_reported_and_ignored(make_root):
    root = _ten_participants(make_root, extra={0: [(POST_ID, "comfortable", "7")]})
    study = load_study(root)
    assert any(i.participant == "P01" and "'7'" in i.reason for i in study.issues)
    table = likert_table(study.post_answers, study.items, [])
    assert table.set_index(["item", "condition"]).loc[("comfortable", "all"), "n"] == 0


def test_likert_csv_written_by_analyze(make_root, tmp_path):
    result = analyze(_ten_participants(make_root), None, tmp_path / "out")
    frame = pd.read_csv(result.tables["likert"])
    row = frame.loc[(frame["item"] == "vib_intuitive") & (frame["condition"] == "all")].iloc[0]
    assert (row["disagree_pct"], row["neutral_pct"], row["agree_pct"]) == (20.0, 20.0, 60.0)
    assert (tmp_path / "out" / "likert.png").is_file()
