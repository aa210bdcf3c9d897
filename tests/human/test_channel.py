"""HumanChannel: unit delay, rumble and dominance per tick, what the device is handed, pacing, events."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from coadapt_study.errors import DeviceError
from coadapt_study.human.channel import ChannelEvents, DisplayPercept, HumanChannel
from coadapt_study.human.devices import ScriptedDevice
from coadapt_study.human.devices.base import HumanCommand
from coadapt_study.human.feedback import RunningDominance, vibrotactile_intensity
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import HumanForceSource
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.testing.doubles import FakeClock, FakeDisplay, FakePlant, ListDevice
from coadapt_study.testing.protocols import changed

DT = 0.02  # agent tick of the default protocol, s
#: AI press ~80 N at z stiffness 100 (Task 1 needs ~127 N in total).
AI_ACTION = np.array([-0.467, 0.0])


@pytest.fixture(scope="module")
def env() -> CoAdaptEnv:
    return CoAdaptEnv(task=1, protocol=shipped_protocol())


def _info(step: int, error: float = 10.0, f_ai: float = 80.0, human: float = 20.0) -> dict[str, Any]:
    return {
        "t_s": (step + 1) * DT, "step": step, "force_error_n": error, "f_meas_n": 80.0 - error,
        "f_ref_n": 80.0, "f_ai_n": f_ai, "f_human_n": human, "contact": True,
    }  # fmt: skip


def _run(env: CoAdaptEnv, channel: HumanChannel, steps: int) -> list[dict[str, Any]]:
    env.set_human(channel)
    env.reset(seed=0)
    infos = []
    for _ in range(steps):
        *_, info = env.step(AI_ACTION)
        infos.append(info)
    env.set_human(None)
    return infos


def test_channel_is_a_human_force_source() -> None:
    with ScriptedDevice(lambda t: 0.0, 100.0, DT) as device:
        assert isinstance(HumanChannel(device, shipped_protocol().human.feedback, True, DT), HumanForceSource)


def test_force_read_at_tick_k_is_applied_by_the_env_at_tick_k_plus_1(env: CoAdaptEnv) -> None:
    k = 6
    with ScriptedDevice(lambda t: 30.0 if t >= k * DT - 1e-9 else 0.0, 100.0, DT) as device:
        infos = _run(env, HumanChannel(device, shipped_protocol().human.feedback, True, DT), 12)
    applied = [info["f_human_n"] for info in infos]
    assert applied[: k + 1] == [0.0] * (k + 1)  # the read of tick k has not arrived at tick k
    assert applied[k + 1 :] == pytest.approx([30.0] * (12 - k - 1))


def test_rumble_reaching_the_device_is_eq13_of_the_force_error_and_info_records_it(env: CoAdaptEnv) -> None:
    fb = shipped_protocol().human.feedback
    with ScriptedDevice(lambda t: 45.0, 100.0, DT) as device:
        infos = _run(env, HumanChannel(device, fb, True, DT), 30)
        sent = list(device.feedback_log)
    expected = [vibrotactile_intensity(i["force_error_n"], fb) for i in infos]
    assert sent == pytest.approx(expected)
    assert [i["rumble"] for i in infos] == pytest.approx(expected)
    assert max(sent) > 0.5  # 45 N brings the force near the target: a strong rumble
    dom = RunningDominance.from_config(fb, DT)
    assert [i["dominance_running"] for i in infos] == pytest.approx(
        [dom.update(i["f_ai_n"], i["f_human_n"]) for i in infos]
    )


def test_visual_only_condition_sends_zero_rumble(env: CoAdaptEnv) -> None:
    with ScriptedDevice(lambda t: 45.0, 100.0, DT) as device:
        infos = _run(env, HumanChannel(device, shipped_protocol().human.feedback, False, DT), 20)
        assert device.feedback_log == [0.0] * 20
    assert all(i["rumble"] == 0.0 for i in infos)
    assert all(0.0 <= i["dominance_running"] <= 1.0 for i in infos)


def test_percept_shows_what_the_display_shows_and_no_force_error() -> None:
    fields = {f.name for f in dataclasses.fields(DisplayPercept)}
    assert fields == {"contact", "human_force_n", "dominance", "t_s", "step"}
    assert not any("error" in f or "meas" in f or "ref" in f for f in fields)


def test_device_is_handed_only_the_rumble_and_the_percept_in_that_order() -> None:
    device = ListDevice([HumanCommand(12.0), HumanCommand(15.0)]).open()
    channel = HumanChannel(device, shipped_protocol().human.feedback, True, DT)
    channel.reset()
    assert channel.after_step(_info(0, human=0.0)) == 12.0
    assert channel.after_step(_info(1, human=12.0)) == 15.0
    names = [name for name, _ in device.calls]
    assert names == ["new_episode", *["send_feedback", "observe", "read"] * 2]
    feedback = [v for n, v in device.calls if n == "send_feedback"]
    assert feedback == pytest.approx([vibrotactile_intensity(10.0)] * 2)
    percepts = [v for n, v in device.calls if n == "observe"]
    assert all(type(p) is DisplayPercept for p in percepts)
    # the percept shows the participant's own input: 0 N at the first tick, then the last press read
    assert [p.human_force_n for p in percepts] == [0.0, 12.0]
    assert percepts[1].step == 1 and percepts[1].t_s == pytest.approx(2 * DT) and percepts[1].contact


def test_button_events_accumulate_until_consumed() -> None:
    commands = [
        HumanCommand(1.0, end_early=True),
        HumanCommand(1.0),
        HumanCommand(1.0, pause=True, connected=False),
        HumanCommand(1.0, confirm=True),
    ]
    device = ListDevice(commands).open()
    channel = HumanChannel(device, shipped_protocol().human.feedback, True, DT)
    channel.reset()
    for k in range(3):
        channel.after_step(_info(k))
    assert channel.consume_events() == ChannelEvents(end_early=True, pause=True, connected=False)
    assert channel.consume_events() == ChannelEvents(connected=False)
    channel.after_step(_info(3))
    assert channel.consume_events() == ChannelEvents(confirm=True, connected=True)


def test_reset_restarts_the_running_dominance() -> None:
    device = ListDevice([HumanCommand(0.0)]).open()
    channel = HumanChannel(
        device, changed(shipped_protocol().human.feedback, dominance_window_s=1.0), False, DT
    )
    channel.reset()
    info = _info(0, f_ai=0.0, human=50.0)
    channel.after_step(info)
    assert info["dominance_running"] == 0.0  # only the human pressed
    channel.reset()
    info = _info(0, f_ai=50.0, human=0.0)
    channel.after_step(info)
    assert info["dominance_running"] == 1.0  # the window forgot the previous episode


def test_paced_ticks_sleep_to_a_drift_corrected_schedule() -> None:
    clock = FakeClock()
    device = ListDevice([HumanCommand(0.0)]).open()
    channel = HumanChannel(
        device, shipped_protocol().human.feedback, False, DT, paced=True, clock=clock, sleep=clock.sleep
    )
    channel.reset()
    t0 = clock.t
    reads = []
    for k in range(5):
        clock.advance(0.003 + 0.001 * k)  # varying computation time must not accumulate as drift
        channel.after_step(_info(k))
        reads.append(channel.last_read_time)
    assert reads == pytest.approx([t0 + (k + 1) * DT for k in range(5)])
    assert channel.late_ticks == 0
    clock.advance(DT + 0.005)  # late by less than a tick: no sleep, the schedule is kept
    channel.after_step(_info(5))
    assert channel.last_read_time == pytest.approx(t0 + 6 * DT + 0.005) and channel.late_ticks == 0
    clock.advance(0.002)  # the next tick catches up: back on the original grid
    channel.after_step(_info(6))
    assert channel.last_read_time == pytest.approx(t0 + 7 * DT)
    clock.advance(3 * DT)  # a stall of more than one tick: re-anchored, counted
    stalled = clock.t
    channel.after_step(_info(7))
    assert channel.late_ticks == 1 and channel.last_read_time == pytest.approx(stalled)
    clock.advance(0.002)
    channel.after_step(_info(8))
    assert channel.last_read_time == pytest.approx(stalled + DT)


def test_unpaced_channel_never_sleeps() -> None:
    clock = FakeClock()
    device = ListDevice([HumanCommand(0.0)]).open()
    channel = HumanChannel(
        device, shipped_protocol().human.feedback, True, DT, clock=clock, sleep=clock.sleep
    )
    channel.reset()
    for k in range(10):
        channel.after_step(_info(k))
    assert clock.sleeps == [] and channel.last_read_time == clock.t


def test_display_is_drawn_every_n_ticks_with_the_runners_state() -> None:
    from coadapt_study.display.state import DisplayState

    display, plant = FakeDisplay(), FakePlant()
    device = ListDevice([HumanCommand(20.0)]).open()
    states: list[DisplayPercept] = []

    def state_fn(p: DisplayPercept) -> DisplayState:
        states.append(p)
        return DisplayState(human_force_n=p.human_force_n, dominance=p.dominance, episode=2, episode_limit=10)

    channel = HumanChannel(
        device,
        shipped_protocol().human.feedback,
        True,
        DT,
        display=display,
        plant=plant,
        draw_every=3,
        state_fn=state_fn,
    )
    channel.reset()
    for k in range(7):
        channel.after_step(_info(k))
    assert [p.step for p in states] == [0, 3, 6]
    assert len(display.frames) == 3 and plant.marker_updates == 3
    assert all(data is plant.data and state.episode == 2 for data, state in display.frames)


def test_a_display_without_the_plant_is_refused() -> None:
    device = ListDevice([HumanCommand(0.0)]).open()
    with pytest.raises(DeviceError, match="plant"):
        HumanChannel(device, shipped_protocol().human.feedback, True, DT, display=FakeDisplay())


def test_a_tick_read_past_its_deadline_counts_as_an_overrun() -> None:
    """late_ticks counts stalls (> 1 tick, re-anchored); overrun_ticks counts every read that came more
    than LATE_TOLERANCE of a tick after its deadline, including a sleep that overshoots."""
    from coadapt_study.human.channel import LATE_TOLERANCE

    clock = FakeClock()
    device = ListDevice([HumanCommand(0.0)]).open()

    def oversleep(dt: float) -> None:
        clock.sleep(dt + 0.5 * DT)

    channel = HumanChannel(
        device, shipped_protocol().human.feedback, False, DT, paced=True, clock=clock, sleep=clock.sleep
    )
    channel.reset()
    clock.advance(0.5 * LATE_TOLERANCE * DT)
    channel.after_step(_info(0))  # on time
    clock.advance(DT + 2 * LATE_TOLERANCE * DT)
    channel.after_step(_info(1))  # past its deadline by 2 tolerances, less than a tick
    assert (channel.overrun_ticks, channel.late_ticks) == (1, 0)
    channel._sleep = oversleep
    channel.after_step(_info(2))  # slept, but woke half a tick late
    assert (channel.overrun_ticks, channel.late_ticks) == (2, 0)
