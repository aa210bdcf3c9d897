"""The inputs the command-line fuzzers share: a tiny protocol and a recorded cohort (:func:`world`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from coadapt_study.protocol.loader import load_protocol
from coadapt_study.testing.fake_cohort import generate_cohort
from coadapt_study.testing.protocols import questionnaire_answers, write_short_protocol

LOCKS = ".locks"


class World(dict):
    """The fuzzer's fixed inputs (a short repr: hypothesis prints it with every failing example)."""

    def __repr__(self) -> str:
        return f"World({self['protocol']})"


def written(root: Path) -> dict[str, int]:
    """Every file under ``root`` and its size, the lock files under ``.locks/`` excepted."""
    return {
        str(p.relative_to(root)): p.stat().st_size
        for p in root.rglob("*")
        if p.is_file() and p.parent.name != LOCKS
    }


@pytest.fixture(scope="package")
def world(tmp_path_factory) -> dict[str, Any]:
    """The inputs the fuzzer mutates: a tiny protocol (1 s episodes, 1 episode per block, 1-episode
    baselines) and a recorded cohort for `analyze` and `retrain` (written by the real recorder)."""
    folder = tmp_path_factory.mktemp("world")
    protocol = write_short_protocol(
        folder / "protocols", episodes=(1, 1, 1), baseline_episodes=1, baseline_seeds=(0,)
    )
    answers = questionnaire_answers(load_protocol(protocol).study)
    cohort = generate_cohort(
        folder / "cohort",
        participants=2,
        tasks=2,
        episodes=2,
        steps=20,
        baseline_seeds=1,
        baseline_episodes=3,
    )
    return World(protocol=protocol, text=protocol.read_text(), cohort=cohort, answers=answers)
