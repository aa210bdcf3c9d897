"""Data written by the real recorder (not the fake-cohort generator) is read without issues."""

from __future__ import annotations

import numpy as np

from coadapt_study.analysis.api import analyze
from coadapt_study.recording.recorder import ParticipantRecorder
from coadapt_study.recording.records import STEP_COLUMNS, StepRecord

from .conftest import POST_ID, hand_protocol

STEPS = 30


def _step(pid: str, task: int, phase: str, episode: int, i: int, f_human: float) -> StepRecord:
    values = dict.fromkeys(STEP_COLUMNS, 0.0)
    f_ai = 18.0
    values.update(
        participant=pid,
        session=1,
        task=task,
        phase=phase,
        episode=episode,
        step=i,
        t_s=i / 50.0,
        f_ai_n=f_ai,
        f_human_n=f_human,
        f_press_n=f_ai + f_human,
        f_meas_n=19.0,
        f_ref_n=20.0,
        force_error_n=1.0,
        stiffness_z=100.0,
        contact=True,
    )
    return StepRecord(**values)


def _record(root, pid: str, condition: str) -> None:
    rec = ParticipantRecorder(root / "participants", pid, 1, condition)
    rec.create({"protocol": hand_protocol(1, 2), "seeds": {"numpy": 1}, "device": "synthetic"})
    for phase, episode, f_human in (("human", 1, 6.0), ("human", 2, 2.0), ("test", 1, 0.0)):
        for i in range(STEPS):
            rec.add_step(_step(pid, 1, phase, episode, i, f_human))
        rms_ai, rms_h = 18.0, f_human
        rec.end_episode(
            {
                "participant": pid,
                "session": 1,
                "condition": condition,
                "task": 1,
                "phase": phase,
                "episode": episode,
                "steps": STEPS,
                "return": 10.0 * episode,
                "r_force": 1.0,
                "r_position": 0.0,
                "r_force_rate": 0.0,
                "r_velocity": 0.0,
                "r_band": 0.0,
                "dominance": rms_ai / (rms_ai + rms_h),
                "force_mae_n": 1.0,
                "force_mae_ratio": 0.05,
                "success": True,
                "stiffness_z_mean": 100.0,
                "f_ai_mean_n": 18.0,
                "f_human_mean_n": f_human,
                "duration_s": 0.6,
                "ended_early": episode == 2,
                "started_at": "2025-03-01T10:00:00+00:00",
                "ended_at": "2025-03-01T10:00:01+00:00",
            }
        )
    rec.answer(POST_ID, "comfortable", 4)
    rec.answer(POST_ID, "comments", "fine")
    rec.finish()


def test_recorded_participant_is_analysed(tmp_path):
    _record(tmp_path, "P01", "vibrotactile_visual")
    result = analyze(tmp_path / "participants", None, tmp_path / "out")
    assert [i.reason for i in result.issues if i.participant == "P01"] == []
    row = result.outcomes.iloc[0]
    assert (row["episodes_used"], bool(row["ended_early"]), bool(row["success"])) == (2, True, True)
    assert np.allclose(result.dominance["dominance"], [0.75, 0.9])
    pooled = result.likert.set_index(["item", "condition"]).loc[("comfortable", "all")]
    assert (pooled["n"], pooled["agree_pct"]) == (1, 100.0)
    assert result.free_text["answer"].tolist() == ["fine"]
