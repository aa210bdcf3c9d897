"""Per-participant outcomes and the study-level comparisons built on them.

* ``outcomes``: per participant and task, the human-phase episodes used, early end, test force MAE and
  success (MAE ratio <= the protocol's threshold), the first human episode within the threshold, the
  last dominance value and the test episode's mean stiffness and AI force.
* ``success_rates``: per task (and condition) the share of tested participants who succeeded.
* ``actions``: learned stiffness K_p,z (1/s^2) and AI press force (N, >= 0 presses down) in the test
  episode, mean +- sd across successful participants beside PPO-only and retrained models.
* ``success_episodes``: per endpoint (``episodes_to_first_success``, ``episodes_to_sustained_success``:
  :mod:`coadapt_study.learning.success`), human-guided vs human + retrain vs PPO-only, with the speed-up
  ratio.
* ``adaptation``: episodes until the human-phase MAE ratio first reached the threshold, per condition.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from coadapt_study.analysis.force_error import BASELINE, RETRAIN, TestTrace
from coadapt_study.analysis.likert import ALL_CONDITIONS
from coadapt_study.analysis.runs import RunData
from coadapt_study.analysis.stats import summarize
from coadapt_study.analysis.study_data import HUMAN_PHASE, PROBE_PHASE, TEST_PHASE, StudyData
from coadapt_study.learning.success import (
    ENDPOINTS,
    FIRST_SUCCESS,
    SUSTAINED_SUCCESS,
    episodes_to_first_success,
    episodes_to_sustained_success,
)

OUTCOME_COLUMNS = [
    "participant",
    "condition",
    "task",
    "episodes_used",
    "ended_early",
    "tested",
    "test_mae_n",
    "test_mae_ratio",
    "success",
    "threshold",
    "first_within_threshold",
    "final_dominance",
    "test_stiffness_z",
    "test_f_ai_n",
    "probes",
    FIRST_SUCCESS,
    SUSTAINED_SUCCESS,
]
SUCCESS_COLUMNS = ["task", "condition", "participants", "tested", "successful", "success_rate_pct"]
ACTION_COLUMNS = ["task", "source", "n", "stiffness_z_mean", "stiffness_z_sd", "f_ai_mean_n", "f_ai_sd_n"]
ETS_COLUMNS = [
    "endpoint",
    "task",
    "method",
    "n",
    "not_reached",
    "mean",
    "sd",
    "median",
    "q1",
    "q3",
    "speedup_vs_ppo",
]
ADAPTATION_COLUMNS = [
    "task",
    "condition",
    "participants",
    "reached",
    "episodes_to_threshold_mean",
    "episodes_to_threshold_sd",
    "final_dominance_mean",
    "final_dominance_sd",
]
RETRAIN_COLUMNS = [
    "participant",
    "task",
    "run",
    "prior_episodes",
    "episodes",
    FIRST_SUCCESS,
    SUSTAINED_SUCCESS,
    "sustain_tests",
    f"total_{FIRST_SUCCESS}",
    f"total_{SUSTAINED_SUCCESS}",
    "final_test_mae_n",
    "final_test_mae_ratio",
    "final_success",
]


def participant_endpoints(
    probes: pd.DataFrame, last_human: int, final_success: bool | None, k: int
) -> tuple[float, float]:
    """(``episodes_to_first_success``, ``episodes_to_sustained_success``) of one participant's block, in
    human episodes (NaN: not reached, or never tested).

    The tests are the probe tests after human episodes (``probe`` rows, in silico) and the block's test
    episode, which follows the last human episode ``last_human``; both endpoints are those of a PPO-only
    run (:mod:`coadapt_study.learning.success`), with ``k`` = ``sustain_tests``. With no probes (a real
    session) the only test is the block's: the first success is ``last_human`` for a successful
    participant, and the sustained endpoint is reached only with ``k = 0``.
    """
    if final_success is None:
        return np.nan, np.nan
    tests = [(int(e), bool(ok)) for e, ok in zip(probes["episode"], probes["success"], strict=True)]
    tests = sorted([t for t in tests if t[0] < last_human] + [(last_human, bool(final_success))])
    first, sustained = episodes_to_first_success(tests), episodes_to_sustained_success(tests, k)
    return (np.nan if first is None else float(first)), (np.nan if sustained is None else float(sustained))


def outcomes_table(study: StudyData) -> pd.DataFrame:
    """One row per participant and task (OUTCOME_COLUMNS; see the module docstring)."""
    rows = []
    for p in study.participants:
        ep = p.episodes
        for task, block in ep.groupby("task", sort=True):
            human = block.loc[block["phase"] == HUMAN_PHASE].sort_values("episode")
            test = block.loc[block["phase"] == TEST_PHASE].sort_values("episode")
            probes = block.loc[block["phase"] == PROBE_PHASE].sort_values("episode")
            last_test = test.iloc[-1] if len(test) else None
            ratio = float(last_test["force_mae_ratio"]) if last_test is not None else np.nan
            within = human.loc[human["force_mae_ratio"] <= p.threshold, "episode"]
            success = bool(ratio <= p.threshold) if np.isfinite(ratio) else None
            first, sustained = (
                participant_endpoints(probes, len(human), success, p.sustain_tests)
                if len(human)
                else (np.nan, np.nan)
            )
            rows.append(
                {
                    "participant": p.id,
                    "condition": p.condition,
                    "task": int(task),
                    "episodes_used": len(human),
                    "ended_early": bool(human["ended_early"].map(lambda v: v is True).any()),
                    "tested": last_test is not None,
                    "test_mae_n": float(last_test["force_mae_n"]) if last_test is not None else np.nan,
                    "test_mae_ratio": ratio,
                    "success": success,
                    "threshold": p.threshold,
                    "first_within_threshold": int(within.iloc[0]) if len(within) else np.nan,
                    "final_dominance": float(human["dominance"].iloc[-1]) if len(human) else np.nan,
                    "test_stiffness_z": float(last_test["stiffness_z_mean"])
                    if last_test is not None
                    else np.nan,
                    "test_f_ai_n": float(last_test["f_ai_mean_n"]) if last_test is not None else np.nan,
                    "probes": len(probes),
                    FIRST_SUCCESS: first,
                    SUSTAINED_SUCCESS: sustained,
                }
            )
    return pd.DataFrame(rows, columns=OUTCOME_COLUMNS)


def success_rates(outcomes: pd.DataFrame, tasks: list[int], conditions: list[str]) -> pd.DataFrame:
    rows = []
    for task in tasks:
        sub = outcomes.loc[outcomes["task"] == task]
        for cond in [*conditions, ALL_CONDITIONS]:
            g = sub if cond == ALL_CONDITIONS else sub.loc[sub["condition"] == cond]
            tested = int(g["tested"].sum())
            ok = int((g["success"] == True).sum())  # noqa: E712 (object column of True/False/None)
            rows.append(
                {
                    "task": task,
                    "condition": cond,
                    "participants": len(g),
                    "tested": tested,
                    "successful": ok,
                    "success_rate_pct": 100.0 * ok / tested if tested else np.nan,
                }
            )
    return pd.DataFrame(rows, columns=SUCCESS_COLUMNS)


def actions_table(
    outcomes: pd.DataFrame,
    tasks: list[int],
    traces: list[TestTrace],
    baseline: list[RunData],
    retrain: list[RunData],
) -> pd.DataFrame:
    """Test-episode mean K_p,z and AI press force; runs use their test trace, else the summary's action."""
    by_run = {(t.source, t.who): t for t in traces if t.source in (BASELINE, RETRAIN)}
    rows = []
    for task in tasks:
        sub = outcomes.loc[(outcomes["task"] == task) & outcomes["tested"]]
        for label, g in (
            ("human-guided, successful", sub.loc[sub["success"] == True]),  # noqa: E712
            ("human-guided, all tested", sub),
        ):
            rows.append(_action_row(task, label, g["test_stiffness_z"], g["test_f_ai_n"]))
        for label, source, runs in (("PPO-only", BASELINE, baseline), ("retrained", RETRAIN, retrain)):
            k, f = [], []
            for run in (r for r in runs if r.task == task):
                trace = by_run.get((source, run.name))
                k.append(trace.stiffness_z_mean if trace else run.summary_number("stiffness_z_final"))
                f.append(trace.f_ai_mean_n if trace else run.summary_number("f_ai_final_n"))
            if k:
                rows.append(_action_row(task, label, k, f))
    return pd.DataFrame(rows, columns=ACTION_COLUMNS)


def _action_row(task: int, source: str, stiffness, force) -> dict:
    k, f = summarize(stiffness), summarize(force)
    return {
        "task": task,
        "source": source,
        "n": k.n,
        "stiffness_z_mean": k.mean,
        "stiffness_z_sd": k.sd,
        "f_ai_mean_n": f.mean,
        "f_ai_sd_n": f.sd,
    }


def retrain_table(retrain: list[RunData]) -> pd.DataFrame:
    rows = []
    for run in retrain:
        prior = run.summary_number("prior_episodes")
        endpoints = {}
        for endpoint in ENDPOINTS:
            value = run.summary_number(endpoint)
            total = run.summary_number(f"total_{endpoint}")
            if not np.isfinite(total) and np.isfinite(prior) and np.isfinite(value):
                total = prior + value
            endpoints |= {endpoint: value, f"total_{endpoint}": total}
        rows.append(
            {
                "participant": run.participant,
                "task": run.task,
                "run": run.name,
                "prior_episodes": prior,
                "episodes": run.summary_number("episodes"),
                "sustain_tests": run.summary_number("sustain_tests"),
                **endpoints,
                "final_test_mae_n": run.summary_number("final_test_mae_n"),
                "final_test_mae_ratio": run.summary_number("final_test_mae_ratio"),
                "final_success": run.summary.get("final_success"),
            }
        )
    return pd.DataFrame(rows, columns=RETRAIN_COLUMNS)


def success_episodes(
    outcomes: pd.DataFrame, retrain: pd.DataFrame, baseline: list[RunData], tasks: list[int]
) -> pd.DataFrame:
    """Per endpoint of :data:`~coadapt_study.learning.success.ENDPOINTS` and task. Human-guided: each
    tested participant's endpoint (:func:`participant_endpoints`: from the probe tests where a simulation
    ran them, else the episodes used by a successful participant); retrain: prior + autonomous episodes
    to it; PPO-only: the baseline summaries'. Mean, sd, median and quartiles are over those that reached
    it (``not_reached`` counts the rest). A participant without probe tests cannot show a sustained
    success with ``k >= 1`` (one test), so the human-guided sustained row counts only participants with
    probe tests or ``k = 0``."""
    rows = []
    for endpoint in ENDPOINTS:
        for task in tasks:
            rows += _endpoint_rows(outcomes, retrain, baseline, task, endpoint)
    return pd.DataFrame(rows, columns=ETS_COLUMNS)


def _endpoint_rows(
    outcomes: pd.DataFrame, retrain: pd.DataFrame, baseline: list[RunData], task: int, endpoint: str
) -> list[dict]:
    """The rows of one endpoint and task (:func:`success_episodes`)."""
    rows = []
    sub = outcomes.loc[(outcomes["task"] == task) & outcomes["tested"]]
    if endpoint == SUSTAINED_SUCCESS:
        sub = sub.loc[(sub["probes"] > 0) | sub[SUSTAINED_SUCCESS].notna()]
    ok = sub[endpoint].astype(float).dropna()
    methods = [("human-guided", ok.tolist(), len(sub) - len(ok))]
    rt = retrain.loc[retrain["task"] == task, f"total_{endpoint}"].astype(float)
    if len(rt):
        methods.append(("human-guided + retrain", rt.dropna().tolist(), int(rt.isna().sum())))
    bl = [r.summary_number(endpoint) for r in baseline if r.task == task]
    if bl:
        reached = [v for v in bl if np.isfinite(v)]
        methods.append(("PPO-only", reached, len(bl) - len(reached)))
    ppo = summarize(bl).mean if bl else np.nan
    for name, values, missing in methods:
        s = summarize(values)
        q1, median, q3 = np.percentile(values, [25, 50, 75]) if len(values) else (np.nan,) * 3
        speed = ppo / s.mean if np.isfinite(ppo) and s.n and s.mean > 0 and name != "PPO-only" else np.nan
        rows.append(
            {
                "endpoint": endpoint,
                "task": task,
                "method": name,
                "n": s.n,
                "not_reached": missing,
                "mean": s.mean,
                "sd": s.sd,
                "median": float(median),
                "q1": float(q1),
                "q3": float(q3),
                "speedup_vs_ppo": speed,
            }
        )
    return rows


def adaptation_table(outcomes: pd.DataFrame, tasks: list[int], conditions: list[str]) -> pd.DataFrame:
    """Episodes until the human-phase force MAE ratio first met the threshold, per task and condition."""
    rows = []
    for task in tasks:
        sub = outcomes.loc[outcomes["task"] == task]
        for cond in [*conditions, ALL_CONDITIONS]:
            g = sub if cond == ALL_CONDITIONS else sub.loc[sub["condition"] == cond]
            e, d = summarize(g["first_within_threshold"]), summarize(g["final_dominance"])
            rows.append(
                {
                    "task": task,
                    "condition": cond,
                    "participants": len(g),
                    "reached": e.n,
                    "episodes_to_threshold_mean": e.mean,
                    "episodes_to_threshold_sd": e.sd,
                    "final_dominance_mean": d.mean,
                    "final_dominance_sd": d.sd,
                }
            )
    return pd.DataFrame(rows, columns=ADAPTATION_COLUMNS)
