"""Fixtures for the analysis tests: small generated cohorts and hand-built participant folders."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from coadapt_study.analysis.api import analyze
from coadapt_study.analysis.fake_cohort import FakeCohort, fake_protocol, generate_cohort
from coadapt_study.analysis.result import AnalysisResult
from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    EPISODES_FILE,
    MANIFEST_FILE,
    QUESTIONNAIRE_COLUMNS,
    QUESTIONNAIRES_FILE,
    REGISTRY_COLUMNS,
    REGISTRY_FILE,
)

SMALL = {
    "participants": 4,
    "tasks": 3,
    "episodes": 4,
    "steps": 60,
    "baseline_seeds": 2,
    "baseline_episodes": 60,
}


@pytest.fixture(scope="session")
def small_cohort(tmp_path_factory) -> FakeCohort:
    """4 participants x 3 tasks x up to 4 human episodes, 2 baseline seeds; generated once."""
    return generate_cohort(tmp_path_factory.mktemp("cohort"), seed=3, **SMALL)


@pytest.fixture(scope="session")
def small_result(small_cohort, tmp_path_factory) -> AnalysisResult:
    return analyze(small_cohort.data, small_cohort.baseline, tmp_path_factory.mktemp("analysis"))


@pytest.fixture
def fresh_cohort(tmp_path) -> FakeCohort:
    """A small cohort the test may damage (2 participants x 2 tasks x 3 episodes)."""
    return generate_cohort(
        tmp_path / "cohort",
        participants=2,
        tasks=2,
        episodes=3,
        steps=40,
        seed=5,
        baseline_seeds=1,
        baseline_episodes=30,
        end_early=False,
    )


def episode_row(pid: str, condition: str, task: int, phase: str, episode: int, **values) -> dict:
    """One episodes.csv row with plausible defaults for every contract column."""
    row = dict.fromkeys(EPISODE_COLUMNS, 0.0)
    row.update(
        {
            "participant": pid,
            "session": 1,
            "condition": condition,
            "task": task,
            "phase": phase,
            "episode": episode,
            "steps": 250,
            "return": 100.0,
            "dominance": 0.5,
            "force_mae_n": 1.0,
            "force_mae_ratio": 0.05,
            "success": True,
            "stiffness_z_mean": 100.0,
            "f_ai_mean_n": 20.0,
            "f_human_mean_n": 2.0,
            "duration_s": 5.0,
            "ended_early": False,
            "started_at": "2025-03-01T10:00:00+00:00",
            "ended_at": "2025-03-01T10:00:05+00:00",
        }
    )
    row.update(values)
    return row


@pytest.fixture
def make_root(tmp_path) -> Callable[..., Path]:
    """Build a data root by hand: ``make_root({"P01": {"condition": ..., "episodes": [...], ...}})``.

    ``answers`` are (questionnaire, item, value) tuples; a participant with ``episodes=None`` gets no
    episodes.csv, with ``answers=None`` no questionnaires.csv.
    """

    def build(participants: dict[str, dict], tasks: int = 1, episodes: int = 10) -> Path:
        root = tmp_path / "participants"
        root.mkdir()
        protocol = fake_protocol(tasks, episodes)
        registry = []
        for pid, spec in participants.items():
            folder = root / pid
            folder.mkdir()
            manifest = {
                "participant": pid,
                "session": 1,
                "condition": spec["condition"],
                "protocol": protocol,
                "seeds": {"numpy": 0},
                "device": "synthetic",
                "started_at": "2025-03-01T10:00:00+00:00",
            }
            (folder / MANIFEST_FILE).write_text(json.dumps(manifest), encoding="utf-8")
            if spec.get("episodes") is not None:
                pd.DataFrame(spec["episodes"], columns=EPISODE_COLUMNS).to_csv(
                    folder / EPISODES_FILE, index=False
                )
            if spec.get("answers") is not None:
                rows = [(pid, q, item, value) for q, item, value in spec["answers"]]
                pd.DataFrame(rows, columns=QUESTIONNAIRE_COLUMNS).to_csv(
                    folder / QUESTIONNAIRES_FILE, index=False
                )
            registry.append((pid, spec["condition"], "completed", 1, "2025-03-01T12:00:00+00:00"))
        pd.DataFrame(registry, columns=REGISTRY_COLUMNS).to_csv(root / REGISTRY_FILE, index=False)
        return root

    return build
