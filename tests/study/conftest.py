"""A shortened protocol for session tests: 1 s episodes, 2-3 episodes per block."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from coadapt_study.protocol import default_protocol_path, load_protocol


def write_short_protocol(
    folder: Path, episodes: tuple[int, int, int] = (3, 2, 2), duration_s: float = 1.0
) -> Path:
    """A copy of the shipped protocol with short episodes and small episode limits, in ``folder``."""
    src = default_protocol_path()
    data = yaml.safe_load(src.read_text())
    for t in (1, 2, 3):
        data["tasks"][f"task{t}"]["duration_s"] = duration_s
    for block, n in zip(data["study"]["blocks"], episodes, strict=True):
        block["max_episodes"] = n
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "short.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    shutil.copy(src.parent / data["study"]["consent"]["file"], folder / data["study"]["consent"]["file"])
    return out


def write_scripted_device(folder: Path, force_n: float = 35.0) -> tuple[str, Path]:
    """A scripted constant press (it never ends a task early) and an answers file for every questionnaire
    of the shipped protocol: the ``--device`` spec and the answers file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    script = folder / "force.csv"
    script.write_text(f"t_s,force_n\n0,{force_n:g}\n")
    study = load_protocol().study
    answers = {
        q.id: {item.id: (3 if item.type == "likert" else "fine") for item in q.items if not item.optional}
        for q in (study.pre_questionnaire, study.post_questionnaire)
    }
    answers["consent"] = {"given": "yes"}
    (folder / "answers.yaml").write_text(yaml.safe_dump(answers))
    return f"scripted:{script}", folder / "answers.yaml"


@pytest.fixture()
def short_protocol(tmp_path: Path) -> Path:
    return write_short_protocol(tmp_path / "protocols")
