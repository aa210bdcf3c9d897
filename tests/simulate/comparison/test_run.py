"""An arm run trains on after its first successful test until the sustained endpoint, or its cap."""

from __future__ import annotations

from types import SimpleNamespace
from typing import ClassVar

import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.simulate.comparison import run as arm_run
from coadapt_study.simulate.comparison.run import ArmJob, run_arm


class ScriptedTrainer:
    """Stands in for :class:`~coadapt_study.ppo.training.EpisodeTrainer`: test ``i`` passes as scripted."""

    script: ClassVar[list[bool]] = []

    def __init__(self, protocol, task, seed, log=None) -> None:
        self.model = SimpleNamespace(record_diagnostics=False, rule=None, update_log=[])
        self.trained = 0
        self.tested = 0

    def set_human(self, source) -> None:
        assert source is None  # ppo_only has no pusher

    def train_episode(self) -> SimpleNamespace:
        self.trained += 1
        return SimpleNamespace(summary=None)

    def test(self) -> SimpleNamespace:
        ok = self.script[self.tested]
        self.tested += 1
        return SimpleNamespace(ratio=0.05 if ok else 0.5, success=ok)


def _run(monkeypatch, script: list[bool], cap: int, k: int):
    monkeypatch.setattr(arm_run, "EpisodeTrainer", ScriptedTrainer)
    monkeypatch.setattr(ScriptedTrainer, "script", script)
    source = ProtocolSource.of(None, (f"learning.evaluation.sustain_tests={k}",))
    return run_arm(ArmJob("ppo_only", 1, "P01", 0, cap, source))  # a test after every episode up to 100


def test_the_run_continues_past_its_first_pass_until_k_further_consecutive_passes(monkeypatch):
    script = [False, True, False, True, True, True] + [False] * 4
    out = _run(monkeypatch, script, cap=10, k=2)
    assert (out.episodes_to_first_success, out.episodes_to_sustained_success) == (2, 4)
    assert out.episodes_run == 6 and [e for e, _ in out.tests] == [1, 2, 3, 4, 5, 6]  # stopped at 6
    assert out.sustain_tests == 2 and out.success


def test_with_k_zero_the_run_stops_at_its_first_pass(monkeypatch):
    out = _run(monkeypatch, [False, True] + [True] * 8, cap=10, k=0)
    assert (out.episodes_to_first_success, out.episodes_to_sustained_success, out.episodes_run) == (2, 2, 2)


def test_a_run_that_reaches_its_cap_mid_run_of_passes_has_only_the_first_success(monkeypatch):
    out = _run(monkeypatch, [False, False, True, True], cap=4, k=2)
    assert (out.episodes_to_first_success, out.episodes_to_sustained_success, out.episodes_run) == (
        3,
        None,
        4,
    )
    assert out.success and out.success_in_human_phase is False


def test_a_run_without_a_pass_reaches_neither_endpoint(monkeypatch):
    out = _run(monkeypatch, [False] * 5, cap=5, k=2)
    assert (out.episodes_to_first_success, out.episodes_to_sustained_success, out.episodes_run) == (
        None,
        None,
        5,
    )
    assert not out.success


def test_an_outcome_with_the_retired_name_is_refused_in_one_line(tmp_path):
    (tmp_path / "outcome.json").write_text('{"arm": "ppo_only", "episodes_to_success": 3}')
    with pytest.raises(RecordingError) as err:
        arm_run.load_arm_outcome(tmp_path)
    assert str(err.value).startswith(f"{tmp_path / 'outcome.json'}: has 'episodes_to_success'")
    assert "\n" not in str(err.value)


def test_an_arm_runs_participant_comes_from_the_persona_file_with_the_runs_persona_overrides():
    source = ProtocolSource.of(None, ["personas.all.learning.prior_guess_mean_n=0"])
    job = ArmJob(arm="coadaptive", task=1, unit="P03", seed=2, episodes=1, protocol=source, index=2)
    edited = arm_run.participant_channel(job, source.load())
    plain = arm_run.participant_channel(
        ArmJob(
            arm="coadaptive",
            task=1,
            unit="P03",
            seed=2,
            episodes=1,
            protocol=ProtocolSource.of(None),
            index=2,
        ),
        source.load(),
    )
    assert edited.device.params.learning.prior_guess_mean_n == 0.0
    assert plain.device.params.learning.prior_guess_mean_n > 0.0
    assert edited.device.persona == plain.device.persona
