"""Post-questionnaire Likert items: disagree / neutral / agree shares per item and feedback condition.

Answers are 1..5; 1-2 count as disagree, 3 as neutral, 4-5 as agree. Percentages are of the valid
answers to that item (``n``), so items a condition did not see simply have a smaller ``n``.
Every function takes the post-questionnaire answers (``StudyData.post_answers``: participant,
questionnaire, item, value, condition).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from coadapt_study.analysis.study_data import ItemSpec

#: The pseudo-condition that pools every participant.
ALL_CONDITIONS = "all"

LIKERT_COLUMNS = [
    "item",
    "group",
    "text",
    "condition",
    "n",
    "disagree_pct",
    "neutral_pct",
    "agree_pct",
    "mean",
]
GROUP_COLUMNS = ["group", "condition", "items", "mean_agree_pct"]


def likert_answers(answers: pd.DataFrame, items: Sequence[ItemSpec]) -> pd.DataFrame:
    """Valid Likert answers: participant, condition, item, value (int 1..5); others are left out."""
    likert_ids = [i.id for i in items if i.type == "likert"]
    if answers.empty or not likert_ids:
        return pd.DataFrame({"participant": [], "condition": [], "item": [], "value": []})
    post = answers.loc[answers["item"].isin(likert_ids)].copy()
    post["value"] = pd.to_numeric(post["value"], errors="coerce")
    post = post.loc[post["value"].isin([1, 2, 3, 4, 5])]
    post["value"] = post["value"].astype(int)
    post["condition"] = post["condition"].astype(object).where(post["condition"].notna(), "unknown")
    # One answer per participant and item: the last one recorded.
    post = post.drop_duplicates(["participant", "item"], keep="last")
    return post[["participant", "condition", "item", "value"]].reset_index(drop=True)


def likert_table(answers: pd.DataFrame, items: Sequence[ItemSpec], conditions: Sequence[str]) -> pd.DataFrame:
    """One row per Likert item and condition (each of ``conditions`` plus ``all``), items in group order."""
    answers = likert_answers(answers, items)
    likert_items = _ordered_by_group([i for i in items if i.type == "likert"])
    rows = []
    for cond in [*conditions, ALL_CONDITIONS]:
        sub = answers if cond == ALL_CONDITIONS else answers.loc[answers["condition"] == cond]
        by_item = {k: g["value"].to_numpy() for k, g in sub.groupby("item")}
        for spec in likert_items:
            rows.append(
                {
                    "item": spec.id,
                    "group": spec.group,
                    "text": spec.text,
                    "condition": cond,
                    **shares(by_item.get(spec.id, np.array([], dtype=int))),
                }
            )
    return pd.DataFrame(rows, columns=LIKERT_COLUMNS)


def shares(values: np.ndarray) -> dict[str, float]:
    """n, disagree/neutral/agree percentages and mean of Likert values 1..5 (NaN shares when n = 0)."""
    values = np.asarray(values)
    n = int(values.size)
    if n == 0:
        return {"n": 0, "disagree_pct": np.nan, "neutral_pct": np.nan, "agree_pct": np.nan, "mean": np.nan}
    return {
        "n": n,
        "disagree_pct": 100.0 * np.count_nonzero(values <= 2) / n,
        "neutral_pct": 100.0 * np.count_nonzero(values == 3) / n,
        "agree_pct": 100.0 * np.count_nonzero(values >= 4) / n,
        "mean": float(values.mean()),
    }


def group_agreement(table: pd.DataFrame) -> pd.DataFrame:
    """Mean of the items' agree percentages per group and condition (items without answers left out)."""
    rows = []
    answered = table.loc[table["n"] > 0]
    for (group, cond), g in answered.groupby(["group", "condition"], sort=False):
        rows.append(
            {
                "group": group,
                "condition": cond,
                "items": len(g),
                "mean_agree_pct": float(g["agree_pct"].mean()),
            }
        )
    return pd.DataFrame(rows, columns=GROUP_COLUMNS)


def agreement_sentences(
    table: pd.DataFrame, groups: pd.DataFrame, condition: str = ALL_CONDITIONS
) -> list[str]:
    """The paper's wording: "70 % agreed that vibrotactile feedback was intuitive (n = 10)", per group."""
    sentences = []
    sub = table.loc[table["condition"] == condition]
    for group, g in sub.groupby("group", sort=False):
        parts = []
        for row in g.itertuples(index=False):
            if row.n == 0:
                parts.append(f"nobody answered {_quote(row.text)}")
            else:
                parts.append(f"{row.agree_pct:.0f} % agreed {_clause(row.text)} (n = {row.n})")
        line = f"**{group_label(group)}**: " + "; ".join(parts) + "."
        summary = groups.loc[(groups["group"] == group) & (groups["condition"] == condition)]
        if len(summary) and summary["items"].iloc[0] > 1:
            mean = summary["mean_agree_pct"].iloc[0]
            line += f" On average {mean:.0f} % agreed with the {group_label(group)} items."
        sentences.append(line)
    return sentences


def choice_counts(answers: pd.DataFrame, items: Sequence[ItemSpec]) -> pd.DataFrame:
    """Counts of each answer to the choice items, per item (skipped answers left out)."""
    ids = {i.id: i for i in items if i.type == "choice"}
    sub = answers.loc[answers["item"].isin(list(ids))] if len(answers) else answers
    sub = sub.loc[sub["value"].astype(str).str.strip() != ""] if len(sub) else sub
    rows = []
    for (item, value), g in sub.groupby(["item", "value"], sort=True):
        rows.append({"item": item, "text": ids[item].text, "value": value, "count": len(g)})
    return pd.DataFrame(rows, columns=["item", "text", "value", "count"])


def free_text_answers(answers: pd.DataFrame, items: Sequence[ItemSpec]) -> pd.DataFrame:
    """Non-empty free-text answers: participant, condition, item, text, answer."""
    ids = {i.id: i for i in items if i.type == "free_text"}
    cols = ["participant", "condition", "item", "text", "answer"]
    if answers.empty or not ids:
        return pd.DataFrame(columns=cols)
    sub = answers.loc[answers["item"].isin(list(ids))]
    sub = sub.loc[sub["value"].astype(str).str.strip() != ""]
    out = pd.DataFrame(
        {
            "participant": sub["participant"],
            "condition": sub["condition"],
            "item": sub["item"],
            "text": sub["item"].map(lambda i: ids[i].text),
            "answer": sub["value"].astype(str),
        }
    )
    return out.reset_index(drop=True)


def group_label(group: str) -> str:
    """``agency_trust`` -> ``agency / trust``."""
    return group.replace("_", " / ")


def _ordered_by_group(items: list[ItemSpec]) -> list[ItemSpec]:
    order = list(dict.fromkeys(i.group for i in items))
    return sorted(items, key=lambda i: order.index(i.group))


def _clause(text: str) -> str:
    """Item text as a "that ..." clause; first-person statements are quoted instead."""
    body = text.strip().rstrip(".!")
    words = body.split()
    if not words or words[0] in {"I", "I'm", "My"} or " I " in f" {body} " or " my " in f" {body.lower()} ":
        return f"with {_quote(text)}"
    if len(words[0]) > 1 and words[0][1:].islower():
        body = body[0].lower() + body[1:]
    return f"that {body}"


def _quote(text: str) -> str:
    return f"“{text.strip()}”"


LEVELS = (1, 2, 3, 4, 5)
LEVEL_COLUMNS = ["item", "condition", "n", *(f"pct_{v}" for v in LEVELS)]


def level_table(answers: pd.DataFrame, items: Sequence[ItemSpec], conditions: Sequence[str]) -> pd.DataFrame:
    """Per Likert item and condition: n and the percentage of each answer 1..5 (NaN when n = 0)."""
    valid = likert_answers(answers, items)
    rows = []
    for cond in conditions:
        sub = valid.loc[valid["condition"] == cond]
        for spec in _ordered_by_group([i for i in items if i.type == "likert"]):
            values = sub.loc[sub["item"] == spec.id, "value"].to_numpy(dtype=int)
            n = int(values.size)
            pct = {f"pct_{v}": 100.0 * np.count_nonzero(values == v) / n if n else np.nan for v in LEVELS}
            rows.append({"item": spec.id, "condition": cond, "n": n, **pct})
    return pd.DataFrame(rows, columns=LEVEL_COLUMNS)
