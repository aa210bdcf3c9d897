"""Fixtures for the analysis tests: small generated cohorts and hand-built participant folders."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from coadapt_study.analysis.api import analyze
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
from coadapt_study.testing.fake_cohort import FakeCohort, generate_cohort

#: The post-questionnaire id of :func:`hand_protocol`.
POST_ID = "post_task2"
#: Hand-written post-questionnaire items (id, text, group, type) of the hand-built folders: the Likert
#: tests' expected sentences are written for these texts. Generated cohorts use the shipped protocol.
HAND_ITEMS = (
    ("vib_intuitive", "Vibrotactile feedback was intuitive.", "feedback", "likert"),
    ("vib_helpful", "Vibrotactile feedback helped me improve my performance.", "feedback", "likert"),
    ("vib_engaging", "I felt more engaged when vibrotactile feedback was used.", "feedback", "likert"),
    ("display_clear", "The dominance display was easy to read.", "feedback", "likert"),
    ("comfortable", "I felt more comfortable with the task over time.", "adaptation", "likert"),
    ("joystick", "I learned to use the joystick more effectively.", "adaptation", "likert"),
    ("robot_reactions", "Over time I better understood the robot's reactions.", "adaptation", "likert"),
    ("satisfied", "I was satisfied with the robot's responses.", "agency_trust", "likert"),
    ("collab_intuitive", "The collaboration with the robot felt intuitive.", "agency_trust", "likert"),
    ("contributed", "My input contributed to the task's success.", "agency_trust", "likert"),
    ("in_control", "I felt in control most of the time.", "agency_trust", "likert"),
    ("preferred_channel", "Which feedback channel did you rely on most?", "feedback", "choice"),
    ("comments", "Any comments on the tasks or the feedback?", "open", "free_text"),
)


def hand_protocol(tasks: int, episodes: int) -> dict:
    """A hand-written slice of a protocol mapping (what the analysis reads) for hand-built folders."""
    return {
        "version": "hand-built-1",
        "learning": {"evaluation": {"success_threshold": 0.12, "sustain_tests": 2}},
        "study": {
            "blocks": [
                {"task": t, "max_episodes": episodes, "selected_only": False} for t in range(1, tasks + 1)
            ],
            "conditions": [
                {
                    "id": "vibrotactile_visual",
                    "label": "Vibrotactile + visual",
                    "vibrotactile": True,
                    "cap": 1000,
                },
                {"id": "visual", "label": "Visual only", "vibrotactile": False, "cap": 1000},
            ],
            "pre_questionnaire": {
                "id": "pre",
                "items": [
                    {
                        "id": "prior_joystick_use",
                        "text": "How often have you used a joystick?",
                        "group": "prior_experience",
                        "type": "likert",
                    },
                ],
            },
            "post_questionnaire": {
                "id": POST_ID,
                "items": [
                    {"id": i, "text": text, "group": g, "type": kind} for i, text, g, kind in HAND_ITEMS
                ],
            },
        },
    }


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
        protocol = hand_protocol(tasks, episodes)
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
