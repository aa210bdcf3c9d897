"""The search within an episode: approach, push for contact, sweep, hold, hill-climb, converge, let go."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from coadapt_study.human.synthetic.episode import Phase, Timing
from coadapt_study.human.synthetic.memory import Beliefs, TaskMemory
from coadapt_study.human.synthetic.motor import Motor
from coadapt_study.human.synthetic.perception import Perception
from coadapt_study.human.synthetic.search import EpisodeSearch
from tests.human.synthetic.conftest import TICK_S, with_section

DELAY_TICKS = 8  # 0.16 s


class World:
    """A search on a quiet hand in a made-up world: rumble and contact as functions of the press."""

    def __init__(
        self, params, start_n: float, memory: TaskMemory | None = None, beliefs: Beliefs | None = None
    ):
        self.params = with_section(params, "motor", noise_sd_n=0.0, drift_sd_n=0.0)
        self.motor = Motor(self.params.motor, TICK_S, 100.0, np.random.default_rng(0))
        perception = Perception(self.params.perception, self.params.learning, DELAY_TICKS, TICK_S)
        self.timing = Timing.of(self.params, TICK_S, 100.0, self.motor.slew_n)
        self.search = EpisodeSearch(
            start_n,
            self.params,
            perception,
            self.timing,
            memory if memory is not None else TaskMemory(guess_n=start_n),
            beliefs if beliefs is not None else Beliefs(expectation=1.0),
            np.random.default_rng(1),
        )
        self.phases: list[Phase] = []
        self.targets: list[float] = []

    def run(
        self, ticks: int, rumble: Callable[[float], float], contact: Callable[[float], bool] = lambda u: True
    ) -> None:
        """``ticks`` agent ticks in the order of the channel: rumble, display, read."""
        for _ in range(ticks):
            u = self.motor.u
            self.search.percepts.receive(rumble(u))
            self.search.percepts.see(contact(u), u, 0.5)
            self.targets.append(self.search.step_tick(u))
            self.motor.press(self.targets[-1])
            self.phases.append(self.search.phase)


def nothing(u: float) -> float:
    return 0.0


def test_it_starts_released_and_approaches_its_start_input_then_waits_to_judge(attentive):
    w = World(attentive, 30.0)
    w.run(8, nothing)
    assert w.phases[:5] == [Phase.APPROACH] * 5  # 5 N per tick: 30 N in six ticks
    assert w.phases[6] is Phase.WAIT
    assert w.search.wait > 0


def test_the_start_input_is_clipped_to_the_sticks_range(attentive):
    assert World(attentive, 130.0).search.target == 100.0
    assert World(attentive, -5.0).search.target == 0.0


def test_without_contact_or_rumble_it_presses_harder_and_floors_where_the_contact_came_back(attentive):
    w = World(attentive, 10.0)
    w.run(120, nothing, contact=lambda u: u >= 40.0)
    push = attentive.vision.push_rate_n_per_s * TICK_S
    first = w.phases.index(Phase.PUSH)
    assert first == DELAY_TICKS  # the lost contact is seen a reaction delay late
    rise = np.diff(w.targets[first : first + 10])
    assert rise == pytest.approx([push] * 9)
    assert w.search.lost_contact
    assert w.search.regained_n is not None and w.search.regained_n >= 40.0
    assert w.phases[-1] is not Phase.PUSH and w.search.dir == 1.0  # judging afresh, upward


def test_feeling_nothing_while_expecting_a_rumble_it_sweeps_at_the_sweep_rate(attentive):
    w = World(attentive, 20.0)
    w.run(150, nothing)
    assert w.phases[-1] is Phase.SWEEP
    sweep = attentive.search.sweep_rate_n_per_s * TICK_S
    assert np.diff(w.targets[-20:]) == pytest.approx([sweep] * 19)  # from 20 N: towards the middle, up


def test_never_having_felt_one_and_no_longer_expecting_it_it_holds_its_guess(attentive):
    w = World(attentive, 20.0, beliefs=Beliefs(expectation=0.0))
    w.run(150, nothing)
    assert w.phases[-1] is Phase.HOLD
    assert set(w.targets[-100:]) == {20.0}


def test_having_felt_one_a_missing_rumble_makes_it_search_rather_than_hold(attentive):
    w = World(attentive, 20.0, beliefs=Beliefs(expectation=0.0, felt_ever=True))
    w.run(150, nothing)
    assert w.phases[-1] is Phase.SWEEP


def test_it_hill_climbs_to_where_the_rumble_is_strongest_and_holds_it(attentive):
    w = World(attentive, 20.0)
    w.run(600, lambda u: max(0.0, 0.9 - abs(u - 45.0) / 50.0))
    s = w.search
    assert s.phase is Phase.CONVERGED
    assert s.reversals >= attentive.search.converge_reversals or s.unchanged > 0
    assert abs(s.target - 45.0) < attentive.search.climb_step_n
    assert s.target > 20.0 + attentive.search.climb_step_n  # it climbed
    assert w.targets[-1] == w.targets[-50]  # holding


def test_a_weaker_rumble_reverses_the_direction_and_it_holds_where_it_felt_strongest_on_the_whole(attentive):
    w = World(attentive, 40.0)
    w.run(400, lambda u: max(0.0, 0.9 - abs(u - 30.0) / 50.0))  # the best is below the start
    s = w.search
    assert max(w.targets) == 40.0 + attentive.search.climb_step_n  # the first step went up: weaker
    assert s.reversals == attentive.search.converge_reversals and s.dir == -1.0
    assert s.step == attentive.search.climb_step_n * attentive.search.step_shrink
    assert s.phase is Phase.CONVERGED
    # the judged inputs weighted by the felt rumble squared, not the single strongest judgement
    weighted = sum(u * r * r for u, r in s.dwells) / sum(r * r for _, r in s.dwells)
    assert s.target == pytest.approx(weighted) and 40.0 < s.target < 48.0


def _handing_over(params) -> TaskMemory:
    # a later episode of the task, in which it felt the rumble at 30 N as strong as now
    return TaskMemory(
        guess_n=30.0, remembered_n=30.0, target_feel=0.8, episodes=1, episode_ticks=1000, felt=True
    )


def test_when_the_rumble_stays_strong_as_it_lets_go_it_stays_let_go(attentive):
    w = World(attentive, 30.0, memory=_handing_over(attentive))
    w.run(500, lambda u: 0.8)  # the robot holds the target alone
    s = w.search
    assert Phase.CONVERGED in w.phases and Phase.RELEASE in w.phases
    assert s.phase is Phase.RELEASED and s.target == 0.0
    release = np.diff([t for t, p in zip(w.targets, w.phases, strict=True) if p is Phase.RELEASE])
    assert release[:-1] == pytest.approx(
        [-attentive.handover.release_rate_n_per_s * TICK_S] * (len(release) - 1)
    )
    assert s.close().let_go


def test_when_the_rumble_weakens_as_it_lets_go_it_presses_back(attentive):
    w = World(attentive, 30.0, memory=_handing_over(attentive))
    w.run(500, lambda u: 0.8 if u > 20.0 else 0.1)  # it is still needed
    s = w.search
    assert s.tried_letting_go and Phase.RELEASE in w.phases
    assert s.phase is not Phase.RELEASED and s.target > 20.0
    assert not s.close().let_go


def test_it_does_not_let_go_before_the_handover_episode(attentive):
    memory = _handing_over(attentive)
    memory.episodes = 0  # the task's first episode (from_episode is 2)
    w = World(attentive, 30.0, memory=memory)
    w.run(500, lambda u: 0.8)
    assert Phase.RELEASE not in w.phases and w.search.phase is Phase.CONVERGED


def test_the_outcome_sums_up_the_episode(attentive):
    w = World(attentive, 20.0)
    w.run(300, lambda u: max(0.0, 0.9 - abs(u - 45.0) / 50.0))
    out = w.search.close()
    assert out.ticks == 300 and out.start_n == 20.0
    assert out.felt_ticks == sum(
        1 for r in w.search.percepts.felt if r >= attentive.perception.rumble_threshold
    )
    assert out.best_n is not None and abs(out.best_n - 45.0) < attentive.search.climb_step_n
    assert len(out.end_contact) == w.timing.late_ticks and all(out.end_contact)
