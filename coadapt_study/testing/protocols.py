"""The shipped protocol shortened for sessions that must finish in seconds, the inputs a scripted
session needs (a device script, an answers file), and a protocol section with a few settings changed.

Only the numbers a test needs to be small change (episode durations, episode limits, and optionally the
PPO-only baselines); everything else is the shipped protocol's, so a short session runs the same code
as a real one.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel

from coadapt_study.protocol import default_protocol_path, load_protocol
from coadapt_study.protocol.study import StudyConfig

#: The file name of a shortened protocol in its folder.
SHORT_PROTOCOL_FILE = "short.yaml"

M = TypeVar("M", bound=BaseModel)


def changed(section: M, **changes: Any) -> M:
    """``section`` (e.g. ``shipped_protocol().human.feedback``) with ``changes`` applied and validated, as a
    protocol file differing in those fields would give it (a protocol section has no defaults to fill)."""
    return type(section).model_validate(section.model_dump() | changes)


def write_short_protocol(
    folder: Path,
    episodes: tuple[int, int, int] = (3, 2, 2),
    duration_s: float = 1.0,
    *,
    baseline_episodes: int | None = None,
    baseline_seeds: tuple[int, ...] | None = None,
) -> Path:
    """A copy of the shipped protocol in ``folder`` (with its consent file) with every task's episodes
    ``duration_s`` long and block ``i``'s human-episode limit ``episodes[i]``; with ``baseline_episodes``
    (every task's PPO-only episodes) and ``baseline_seeds``, short baselines too. Returns its path."""
    src = default_protocol_path()
    data = yaml.safe_load(src.read_text(encoding="utf-8"))
    for t in (1, 2, 3):
        data["tasks"][f"task{t}"]["duration_s"] = duration_s
    for block, n in zip(data["study"]["blocks"], episodes, strict=True):
        block["max_episodes"] = n
    if baseline_episodes is not None:
        data["learning"]["baseline"]["episodes"] = dict.fromkeys((1, 2, 3), baseline_episodes)
    if baseline_seeds is not None:
        data["learning"]["baseline"]["seeds"] = list(baseline_seeds)
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / SHORT_PROTOCOL_FILE
    out.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    consent = data["study"]["consent"]["file"]
    shutil.copy(src.parent / consent, folder / consent)
    return out


def questionnaire_answers(study: StudyConfig) -> dict[str, dict[str, Any]]:
    """An answer to every required item of ``study``'s pre- and post-questionnaires: 3 (neutral) on a
    Likert item, ``"fine"`` on any other."""
    return {
        q.id: {item.id: (3 if item.type == "likert" else "fine") for item in q.items if not item.optional}
        for q in (study.pre_questionnaire, study.post_questionnaire)
    }


def write_scripted_device(folder: Path, force_n: float = 35.0) -> tuple[str, Path]:
    """A scripted constant press of ``force_n`` N (it never ends a task early) and an answers file for
    every questionnaire of the shipped protocol, with consent given, in ``folder``: the ``--device``
    spec and the answers file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    script = folder / "force.csv"
    script.write_text(f"t_s,force_n\n0,{force_n:g}\n", encoding="utf-8")
    answers = questionnaire_answers(load_protocol().study)
    answers["consent"] = {"given": "yes"}
    (folder / "answers.yaml").write_text(yaml.safe_dump(answers), encoding="utf-8")
    return f"scripted:{script}", folder / "answers.yaml"
