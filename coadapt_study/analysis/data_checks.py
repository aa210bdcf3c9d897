"""Checks of loaded study data beside the reading: each finding becomes a :class:`~.files.DataIssue`.

Missing episodes in a task block, a test episode without human ones, a recorded ``success`` that
contradicts the threshold, Likert and choice answers outside their items, blocks left short without an
early end, events of ``events.jsonl`` a reader must know (interruptions, fallbacks, divergence, late
ticks), files the recorder set aside on resume, ``episodes.csv`` columns outside the contract, values
the recorder never writes (a NaN or infinite return) and a steps file whose stamps name another episode
(one copied over another). None of them raises: the data that is there is kept.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coadapt_study.analysis.files import DataIssue, dig, one_line
from coadapt_study.analysis.study_data import (
    BOOL_EPISODE_COLUMNS,
    HUMAN_PHASE,
    TEST_PHASE,
    TEXT_EPISODE_COLUMNS,
    ItemSpec,
    ParticipantData,
    TaskBlockInfo,
)
from coadapt_study.errors import RecordingError, shown
from coadapt_study.recording.readers import read_events
from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    EPISODES_FILE,
    EVENTS_FILE,
    REWARD_TERMS,
    STEPS_DIR,
    parse_steps_filename,
)

#: Events of events.jsonl that a reader of the results must know about, with how to say them.
_NOTABLE_EVENTS = {
    "session_interrupted": "session {session} interrupted ({error}: {message})",
    "checkpoint_fallback": (
        "task {task}: checkpoint of episode {episode} torn ({reason}); resumed from the one before"
    ),
    "episode_diverged": "task {task} {phase} episode {episode}: the simulation diverged after {steps} ticks",
    "truncated_record_moved": "a partial last line of {file} was set aside on resume",
    "orphan_renamed": "{file} of an unfinished episode was set aside on resume",
}
#: ``episodes.csv`` columns the recorder always writes as finite numbers (a NaN or inf is not its own).
FINITE_EPISODE_COLUMNS = ("steps", "return", *REWARD_TERMS, "force_mae_n", "duration_s")
#: The stamp columns of a steps file that must agree with its name (task, phase, episode).
STEP_STAMPS = ("task", "phase", "episode")

#: A paced episode is reported when more than this fraction of its ticks were late.
LATE_FRACTION_REPORTED = 0.01


def note_events(folder: Path, pid: str, issues: list[DataIssue]) -> None:
    """What ``events.jsonl`` says happened beside the data: interruptions, fallbacks, divergence, late
    ticks of paced episodes (each becomes a data issue of the report)."""
    if not (folder / EVENTS_FILE).exists():
        issues.append(DataIssue(pid, None, f"{EVENTS_FILE} missing: the session's events are unknown"))
        return
    try:
        events = read_events(folder)
    except RecordingError as exc:
        issues.append(DataIssue(pid, None, f"{EVENTS_FILE} unreadable: {one_line(exc)}"))
        return
    for e in events:
        name = e.get("event")
        if name in _NOTABLE_EVENTS:
            try:
                text = _NOTABLE_EVENTS[name].format(**e)
            except (KeyError, IndexError, ValueError):
                text = f"event {name}"
            task = e.get("task")
            issues.append(DataIssue(pid, int(task) if isinstance(task, int) else None, text))
        elif name == "pacing" and float(e.get("late_fraction") or 0.0) > LATE_FRACTION_REPORTED:
            issues.append(
                DataIssue(
                    pid,
                    e.get("task"),
                    f"task {e.get('task')} episode {e.get('episode')}: "
                    f"{100 * float(e['late_fraction']):.1f} % of the paced ticks were late",
                )
            )


def check_task_blocks(pid: str, episodes: pd.DataFrame, issues: list[DataIssue]) -> None:
    for task, block in episodes.groupby("task", sort=True):
        human = block.loc[block["phase"] == HUMAN_PHASE, "episode"].astype(int).tolist()
        tests = block.loc[block["phase"] == TEST_PHASE]
        if human:
            gaps = sorted(set(range(1, max(human) + 1)) - set(human))
            if gaps:
                issues.append(
                    DataIssue(
                        pid, int(task), f"human episode(s) {_ranges(gaps)} missing from {EPISODES_FILE}"
                    )
                )
        if tests.empty:
            issues.append(DataIssue(pid, int(task), f"{len(human)} human episode(s), no test episode"))
        elif not human:
            issues.append(DataIssue(pid, int(task), "test episode without any human-phase episode"))


def check_success_flags(pid: str, episodes: pd.DataFrame, threshold: float, issues: list[DataIssue]) -> None:
    """The recorded ``success`` of a test episode must agree with force_mae_ratio <= threshold."""
    tests = episodes.loc[(episodes["phase"] == TEST_PHASE) & episodes["force_mae_ratio"].notna()]
    for row in tests.itertuples(index=False):
        expected = bool(row.force_mae_ratio <= threshold)
        if row.success is not None and bool(row.success) != expected:
            issues.append(
                DataIssue(
                    pid,
                    int(row.task),
                    f"test episode {row.episode}: recorded success={row.success} but MAE ratio "
                    f"{row.force_mae_ratio:.3f} vs threshold {threshold}; the ratio is used",
                )
            )


def check_questionnaire_values(
    participants: list[ParticipantData], items: list[ItemSpec], issues: list[DataIssue]
) -> None:
    likert_ids = {i.id for i in items if i.type == "likert"}
    # An item nobody in a condition answered was evidently not asked there (e.g. vibrotactile items in a
    # visual-only condition); only items others in the same condition answered count as unanswered.
    asked: dict[str | None, set[str]] = {}
    for p in participants:
        answered_any = p.post_answers.loc[p.post_answers["value"].astype(str).str.strip() != "", "item"]
        asked.setdefault(p.condition, set()).update(set(answered_any) & likert_ids)
    for p in participants:
        post = p.post_answers
        if post.empty:
            continue
        unknown = sorted(set(post["item"]) - {i.id for i in items})
        if unknown and items:
            issues.append(
                DataIssue(
                    p.id, None, f"answers for item(s) not in the protocol ignored: {', '.join(unknown)}"
                )
            )
        sub = post.loc[post["item"].isin(likert_ids)]
        values = pd.to_numeric(sub["value"], errors="coerce")
        bad = ~values.isin([1, 2, 3, 4, 5]) & (sub["value"].astype(str).str.strip() != "")
        for item, value in sub.loc[bad, ["item", "value"]].itertuples(index=False):
            issues.append(
                DataIssue(p.id, None, f"Likert item {item!r} has value {value!r} (expected 1..5); ignored")
            )
        answered = set(sub.loc[~bad & values.notna(), "item"])
        unanswered = sorted(asked.get(p.condition, set()) - answered)
        if unanswered:
            issues.append(
                DataIssue(p.id, None, f"Likert item(s) unanswered or skipped: {', '.join(unanswered)}")
            )


def check_pre_answers(p: ParticipantData, issues: list[DataIssue]) -> None:
    """The pre-questionnaire's answers against its items in the participant's own protocol: a Likert
    point outside 1..scale or a choice not among the options is reported (the analysis does not use them
    in any statistic, but a reader of the data must know)."""
    spec = dig(p.manifest, "protocol", "study", "pre_questionnaire") or {}
    qid = spec.get("id")
    if not qid:
        return
    answers = p.questionnaires.loc[p.questionnaires["questionnaire"] == qid]
    by_id = {str(i.get("id")): i for i in spec.get("items") or [] if isinstance(i, dict)}
    for item_id, value in answers[["item", "value"]].itertuples(index=False):
        item = by_id.get(str(item_id))
        text = str(value).strip()
        if item is None:
            issues.append(DataIssue(p.id, None, f"{qid} answer for an item not in the protocol: {item_id!r}"))
        elif not text:
            continue
        elif item.get("type") == "likert":
            scale = int(item.get("scale") or 5)
            if not (text.isdigit() and 1 <= int(text) <= scale):
                issues.append(
                    DataIssue(p.id, None, f"{qid} item {item_id!r} has value {value!r} (expected 1..{scale})")
                )
        elif item.get("type") == "choice" and text not in [str(o) for o in item.get("options") or []]:
            issues.append(
                DataIssue(p.id, None, f"{qid} item {item_id!r} has value {value!r}, not one of its options")
            )


def check_blocks_done(
    participants: list[ParticipantData],
    blocks: dict[int, TaskBlockInfo],
    registry: dict[str, dict[str, Any]] | None,
    issues: list[DataIssue],
) -> None:
    """A block every participant runs but without rows, or stopped short of its limit without an early end."""
    for p in participants:
        if p.episodes.empty:
            continue  # already reported (missing or empty episodes.csv)
        status = (registry or {}).get(p.id, {}).get("status")
        status_note = f" (registry status {status!r})" if status else ""
        for task, block in sorted(blocks.items()):
            rows = p.episodes.loc[(p.episodes["task"] == task) & (p.episodes["phase"] == HUMAN_PHASE)]
            if rows.empty:
                if not block.selected_only:
                    issues.append(DataIssue(p.id, task, f"no episodes recorded for this task{status_note}"))
                continue
            ended_early = rows["ended_early"].map(lambda v: v is True).any()
            if block.max_episodes and len(rows) < block.max_episodes and not ended_early:
                issues.append(
                    DataIssue(
                        p.id,
                        task,
                        f"partial task: {len(rows)} of {block.max_episodes} human episodes, not ended early"
                        f"{status_note}",
                    )
                )


def note_set_aside_files(folder: Path, pid: str, issues: list[DataIssue]) -> None:
    """Files the recorder set aside on resume: unfinished episodes (``*.orphan-*``), cut partial lines
    (``*.truncated-*``). Their data is not analysed, but it exists."""
    for sub in (folder, folder / STEPS_DIR):
        if not sub.is_dir():
            continue
        for entry in sorted(sub.iterdir()):
            if ".orphan-" in entry.name:
                key = parse_steps_filename(entry.name.split(".orphan-")[0])
                task = key[0] if key else None
                issues.append(
                    DataIssue(
                        pid,
                        task,
                        f"{entry.relative_to(folder).as_posix()}: unfinished episode set aside on resume;"
                        " not analysed",
                    )
                )
            elif ".truncated-" in entry.name:
                issues.append(
                    DataIssue(pid, None, f"{entry.name}: partial line set aside on resume; not analysed")
                )


def _ranges(numbers: list[int]) -> str:
    """[3, 4, 5, 9] -> '3-5, 9'."""
    parts, start, prev = [], numbers[0], numbers[0]
    for n in [*numbers[1:], None]:
        if n is not None and n == prev + 1:
            prev = n
            continue
        parts.append(f"{start}" if start == prev else f"{start}-{prev}")
        if n is not None:
            start = prev = n
    return ", ".join(parts)


def check_episode_columns(pid: str, found: list[str], issues: list[DataIssue]) -> None:
    """Columns of ``episodes.csv`` the contract does not have are named (and left out of the analysis)."""
    extra = [c for c in found if c not in EPISODE_COLUMNS]
    if extra:
        names = ", ".join(shown(c, 30) for c in extra[:3]) + (" ..." if len(extra) > 3 else "")
        issues.append(
            DataIssue(pid, None, f"{EPISODES_FILE} has columns outside the contract ({names}); ignored")
        )


def check_finite_values(pid: str, raw: pd.DataFrame, issues: list[DataIssue]) -> None:
    """A NaN or infinite value in a column the recorder always writes finite
    (:data:`FINITE_EPISODE_COLUMNS`) is named."""
    for c in FINITE_EPISODE_COLUMNS:
        if c not in raw.columns:
            continue
        values = pd.to_numeric(raw[c], errors="coerce")
        bad = raw[c].isna() | np.isinf(values.fillna(0.0))  # text that is no number: reported apart
        for row in raw.index[bad]:
            value = raw.at[row, c]
            issues.append(
                DataIssue(
                    pid, None, f"{EPISODES_FILE} row {int(row) + 1}: {c} = {value} is missing or not finite"
                )
            )


def check_step_stamps(
    pid: str, key: tuple[int, str, int], stamps: pd.DataFrame, name: str, issues: list[DataIssue]
) -> None:
    """A steps file whose rows are stamped with another (task, phase, episode) than its name's (a file
    copied over another) is named."""
    found = {tuple(r) for r in stamps[list(STEP_STAMPS)].drop_duplicates().itertuples(index=False)}
    other = sorted((int(t), str(p), int(e)) for t, p, e in found if (int(t), str(p), int(e)) != key)
    if other:
        t, p, e = other[0]
        what = f"holds the ticks of task {t} {p} episode {e}, not its own"
        issues.append(DataIssue(pid, key[0], f"{STEPS_DIR}/{name} {what}"))


def report_unparsed_numbers(
    raw: pd.DataFrame, typed: pd.DataFrame, pid: str, issues: list[DataIssue]
) -> None:
    """A value in a numeric column that is not a number (typed as missing) is named, never silent."""
    for c in EPISODE_COLUMNS:
        if c in TEXT_EPISODE_COLUMNS or c in BOOL_EPISODE_COLUMNS:
            continue
        lost = raw[c].notna() & typed[c].isna() & (raw[c].astype(str).str.strip() != "")
        for row, value in raw.loc[lost, c].items():
            issues.append(
                DataIssue(
                    pid,
                    None,
                    f"{EPISODES_FILE} row {int(row) + 1}: {c} = {value!r} is not a number; "
                    "treated as missing",
                )
            )
