"""``comparison.md``: per endpoint and task, in plain words, which arms needed fewer or more episodes than
the reference arm, and whether the data can tell, with the numbers of ``comparison_stats.csv``. Each
endpoint (:mod:`coadapt_study.learning.success`) has its own section, which names it.

The direction is read off the probability of improvement (above one half: the arm tends to succeed
sooner). Whether the data can tell is the Holm-adjusted log-rank test at :data:`ALPHA`; the paired sign
test is reported beside it, and where the two disagree the text says so.
"""

from __future__ import annotations

import math

import pandas as pd

from coadapt_study.analysis.comparison.arm_stats import (
    ALPHA,
    IQM,
    KM_MEDIAN,
    LOGRANK,
    POI,
    SIGN_TEST,
    format_p,
)
from coadapt_study.analysis.comparison.rule_diagnostics import rule_markdown
from coadapt_study.analysis.comparison.runs import COMPARISON_FILE, Caps, arm_runs, arms_in_order, tasks_of
from coadapt_study.arms import REFERENCE_ARM
from coadapt_study.learning.success import FIRST_SUCCESS, endpoint_words

_INTRO = (
    "Each unit is one participant (or PPO seed) trained in every arm with the same PPO seed. "
    "Two endpoints are analysed, each in its own section: `episodes_to_first_success`, the training "
    "episode of the first successful test, and `episodes_to_sustained_success`, that of the first test "
    "of a run of {runs} consecutive successful tests (`learning.evaluation.sustain_tests` = {k}; an arm "
    "trains on after its first success until then or its cap). A unit "
    "that did not reach the endpoint is censored at its arm's cap (Kaplan–Meier, lifelines) or, for the "
    "interquartile mean (IQM) and the probability of improvement, counted as the cap. "
    "*P(faster)* is P(the arm needs fewer episodes than {ref}) + ½ P(tie), both arms at their common "
    "cap: 0.5 is no difference. The log-rank test compares the Kaplan–Meier curves; the sign test counts, "
    "unit by unit, which arm succeeded first (a tie when both succeeded at the same episode or neither did). "
    "p values are two-sided, Holm-adjusted across the arms of a task; the data can tell when the adjusted "
    "log-rank p is below {alpha:g}."
)


def comparison_markdown(
    frame: pd.DataFrame,
    stats: pd.DataFrame,
    caps: Caps,
    reference: str = REFERENCE_ARM,
    *,
    source: str = COMPARISON_FILE,
    diagnostics: pd.DataFrame | None = None,
) -> str:
    """The text of ``comparison.md`` from the runs (``frame``) and their :func:`comparison_stats` table;
    with ``diagnostics`` (``arm_diagnostics.csv``, :func:`.rule_diagnostics.read_rule_diagnostics`), each
    task's table of what the importance rules did (:mod:`.rule_diagnostics`), once, after the endpoints'
    sections (the rules' diagnostics do not depend on the endpoint)."""
    k = _sustain_tests(frame)
    runs = "k + 1" if k is None else k + 1
    lines = ["# Arm comparison: episodes to success", ""]
    lines += [_INTRO.format(ref=f"`{reference}`", alpha=ALPHA, k="k" if k is None else k, runs=runs), ""]
    endpoints = list(dict.fromkeys(stats["endpoint"])) if len(stats) else [FIRST_SUCCESS]
    for endpoint in endpoints:
        words = endpoint_words(endpoint, k)
        lines += [f"## `{endpoint}`: {words}", "", f"Every number in this section is of `{endpoint}`.", ""]
        at = stats[stats["endpoint"] == endpoint]
        lines += _endpoint_section(frame, at, caps, reference, source, endpoint)
    lines += _rule_section(diagnostics, tasks_of(arm_runs(frame, caps, source=source)))
    return "\n".join(lines).rstrip("\n") + "\n"


def _rule_section(diagnostics: pd.DataFrame | None, tasks: list[int]) -> list[str]:
    """The section of what the importance rules did, a table per task that has diagnostics."""
    lines: list[str] = []
    for task in tasks:
        table = rule_markdown(diagnostics, task)
        if table:
            lines += [f"### Task {task}", "", *table]
    return ["## What the importance rules did", "", *lines] if lines else []


def _sustain_tests(frame: pd.DataFrame) -> int | None:
    """The ``k`` of the runs' sustained endpoint (None where the table does not say or mixes values)."""
    values = set(frame["sustain_tests"].dropna().astype(int)) if "sustain_tests" in frame else set()
    return values.pop() if len(values) == 1 else None


def _endpoint_section(
    frame: pd.DataFrame, stats: pd.DataFrame, caps: Caps, reference: str, source: str, endpoint: str
) -> list[str]:
    """The per-task tables and verdicts of one endpoint."""
    runs = arm_runs(frame, caps, endpoint=endpoint, source=source)
    index = {(int(r.task), str(r.arm), str(r.test)): r for r in stats.itertuples(index=False)}
    lines: list[str] = []
    for task in tasks_of(runs):
        arms = arms_in_order(runs, task, reference)
        cap_text = ", ".join(f"{a} {runs[(a, task)].cap}" for a in arms)
        lines += [f"### Task {task}", "", f"Caps (episodes): {cap_text}.", ""]
        lines += _table(index, task, arms, reference)
        lines.append("")
        if reference not in arms:
            lines += [f"No `{reference}` runs in task {task}: no arm can be compared with it.", ""]
            continue
        for arm in arms:
            if arm != reference:
                lines.append(f"- {_verdict(index, task, arm, reference)}")
        if len(arms) == 1:
            lines.append(f"- Only `{reference}` ran in task {task}: nothing to compare.")
        lines.append("")
    return lines


def _get(index: dict, task: int, arm: str, test: str):
    return index.get((task, arm, test))


def _num(value: object) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan
    return out


def _text(value: object) -> str:
    return "" if value is None or (isinstance(value, float) and math.isnan(value)) else str(value)


def _table(index: dict, task: int, arms: list[str], reference: str) -> list[str]:
    head = (
        f"| arm | succeeded | KM median [95 % CI] | IQM, failures at cap [95 % CI] | P(faster than "
        f"{reference}) [95 % CI] | log-rank p (Holm) | first / later / tied (sign test p, Holm) |"
    )
    lines = [head, "|---|---|---|---|---|---|---|"]
    for arm in arms:
        km = _get(index, task, arm, KM_MEDIAN)
        cells = [f"`{arm}`", f"{int(km.successes)}/{int(km.units)}" if km is not None else "–"]
        cells.append(_text(km.reported) if km is not None else "–")
        iqm = _get(index, task, arm, IQM)
        cells.append(_text(iqm.reported) if iqm is not None else "–")
        if arm == reference:
            cells += ["(reference)", "", ""]
        else:
            poi = _get(index, task, arm, POI)
            cells.append(_text(poi.reported) or "not run" if poi is not None else "–")
            cells.append(_p_cell(_get(index, task, arm, LOGRANK)))
            sign = _get(index, task, arm, SIGN_TEST)
            if sign is None or not math.isfinite(_num(sign.wins)):
                cells.append("not run")
            else:
                cells.append(f"{int(sign.wins)} / {int(sign.losses)} / {int(sign.ties)} ({_p_pair(sign)})")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _p_pair(row) -> str:
    p, holm = _num(row.p), _num(row.p_holm)
    if not math.isfinite(p):
        return "not run"
    return f"{format_p(p)}, Holm {format_p(holm)}"


def _p_cell(row) -> str:
    return "–" if row is None else _p_pair(row)


def _direction(poi: float, reference: str) -> str:
    if not math.isfinite(poi):
        return f"could not be compared with `{reference}`"
    if poi > 0.5:
        return f"tended to need fewer episodes than `{reference}`"
    if poi < 0.5:
        return f"tended to need more episodes than `{reference}`"
    return f"tended neither way against `{reference}`"


def _why(row) -> str:
    note = _text(row.note) if row is not None else ""
    return note.removeprefix("not run: ") or "not run"


def _verdict(index: dict, task: int, arm: str, reference: str) -> str:
    km, ref_km = _get(index, task, arm, KM_MEDIAN), _get(index, task, reference, KM_MEDIAN)
    if int(km.successes) == 0 and int(ref_km.successes) == 0:
        return (
            f"**`{arm}`**: neither it nor `{reference}` succeeded in any unit ({int(km.units)} and "
            f"{int(ref_km.units)} units): the data say nothing about which is faster."
        )
    poi, lr, sign = (_get(index, task, arm, t) for t in (POI, LOGRANK, SIGN_TEST))
    poi_value = _num(poi.estimate) if poi is not None else math.nan
    text = f"**`{arm}`** {_direction(poi_value, reference)}"
    text += f": KM median {_text(km.reported)} against {_text(ref_km.reported)} episodes"
    if math.isfinite(poi_value):
        text += f"; P(faster) = {_text(poi.reported)}"
    text += "."
    lr_p, lr_holm = (_num(lr.p), _num(lr.p_holm)) if lr is not None else (math.nan, math.nan)
    sign_p = _num(sign.p_holm) if sign is not None else math.nan
    if not math.isfinite(lr_p):
        text += f" The log-rank test did not run ({_why(lr)})."
    elif lr_holm < ALPHA:
        text += f" The data can tell: log-rank p = {format_p(lr_p)} (Holm {format_p(lr_holm)})."
    else:
        text += f" The data cannot tell them apart: log-rank p = {format_p(lr_p)} (Holm {format_p(lr_holm)})."
    if sign is not None and math.isfinite(_num(sign.p)):
        paired = (
            f"unit by unit it was first in {int(sign.wins)}, later in {int(sign.losses)} and tied in "
            f"{int(sign.ties)} of {int(sign.wins + sign.losses + sign.ties)} paired units (sign test p = "
            f"{format_p(_num(sign.p))}, Holm {format_p(sign_p)})"
        )
        agree = (sign_p < ALPHA) == (math.isfinite(lr_holm) and lr_holm < ALPHA)
        if agree:
            text += f" Paired: {paired}."
        elif sign_p < ALPHA:
            text += f" But {paired}: the paired test can tell where the log-rank test cannot."
        else:
            text += f" Paired: {paired}, which on its own could not tell."
    elif sign is not None:
        text += f" The paired sign test did not run ({_why(sign)})."
    return text
