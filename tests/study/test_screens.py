"""The task screens (start, running, learning) and the wait for ✕ shared by the session and the demo."""

from __future__ import annotations

import os

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from typing import Any

import pygame
import pytest

from coadapt_study.display.state import PROMPT_LEARNING, PROMPT_RUNNING, PROMPT_START, DisplayState
from coadapt_study.human.channel import DisplayPercept
from coadapt_study.human.devices.base import HumanCommand
from coadapt_study.study.screens import TaskScreens, task_title, wait_for_confirm
from coadapt_study.testing.doubles import (
    FakeDisplay,
    FakePlant,
    ListDevice,  # replays commands; .i counts the reads
)

TICK_S = 0.02


def _press(force_n: float, confirm: bool = False) -> HumanCommand:
    return HumanCommand(force_n=force_n, confirm=confirm)


# -- the screens ----------------------------------------------------------------------------------------
def test_task_title_names_the_task_kind(protocol) -> None:
    assert task_title(protocol, 1) == f"Task 1: {protocol.tasks.task1.kind.replace('_', ' ')}"


def test_a_blocks_running_screen_shows_the_percept_clipped_to_full_scale(protocol) -> None:
    screens = TaskScreens.for_block(protocol, 2, episode_limit=7)
    fmax = protocol.human.device.force_max_n
    percept = DisplayPercept(contact=True, human_force_n=fmax + 30.0, dominance=0.25, t_s=1.0, step=50)
    state = screens.running(percept, episode=3)
    assert state == DisplayState(
        human_force_n=fmax, force_max_n=fmax, dominance=0.25, episode=3, episode_limit=7,
        task=task_title(protocol, 2), prompt=PROMPT_RUNNING, contact=True,
    )  # fmt: skip


def test_a_blocks_start_and_learning_screens_name_only_the_task_number(protocol) -> None:
    screens = TaskScreens.for_block(protocol, 2, episode_limit=7)
    fmax = protocol.human.device.force_max_n
    start = screens.start(40.0, episode=4)
    assert start == DisplayState(
        human_force_n=40.0, force_max_n=fmax, episode=4, episode_limit=7, task="Task 2", prompt=PROMPT_START
    )
    learning = screens.learning(0.6, episode=4)
    assert learning == DisplayState(
        force_max_n=fmax, episode=4, episode_limit=7, task="Task 2", prompt=PROMPT_LEARNING, progress=0.6
    )
    assert learning.dominance is None and not learning.contact


def test_the_demo_screens_are_one_episode_named_by_the_task_kind(protocol) -> None:
    screens = TaskScreens.for_demo(protocol, 3)
    assert screens.title == screens.heading == task_title(protocol, 3)
    assert screens.episode_limit == 1
    assert screens.start(0.0, 0).task == task_title(protocol, 3)


# -- the wait for confirm -------------------------------------------------------------------------------
def test_without_a_window_it_polls_the_device_once_a_tick_until_confirm() -> None:
    device = ListDevice([_press(5.0), _press(9.0), _press(0.0, confirm=True), _press(1.0)]).open()
    slept: list[float] = []
    wait_for_confirm(
        device, lambda f: pytest.fail("no screen without a window"), tick_s=TICK_S, sleep=slept.append
    )
    assert device.i == 3
    assert slept == [TICK_S, TICK_S]


def test_the_start_screen_shows_the_press_read_at_the_previous_poll(protocol) -> None:
    device = ListDevice([_press(5.0), _press(130.0), _press(20.0, confirm=True)]).open()
    display, plant = FakeDisplay(), FakePlant()
    screens = TaskScreens.for_block(protocol, 1, episode_limit=10)
    frames: list[Any] = []
    wait_for_confirm(
        device, lambda f: screens.start(f, 2), tick_s=TICK_S, sleep=lambda s: None, display=display,
        plant=plant, on_frame=frames.append,
    )  # fmt: skip
    fmax = protocol.human.device.force_max_n
    assert [s.human_force_n for s in display.states] == [0.0, 5.0, min(130.0, fmax)]
    assert {(s.prompt, s.episode, s.task) for s in display.states} == {(PROMPT_START, 2, "Task 1")}
    assert plant.marker_updates == 3
    assert frames == [display] * 3
    assert display.pumps == 2  # the device's confirm ends the wait before the window is read


def test_enter_in_the_window_starts_without_the_devices_confirm() -> None:
    enter = pygame.event.Event(pygame.KEYDOWN, key=pygame.K_RETURN)
    display = FakeDisplay(events_per_poll=[[], [], [enter]])
    device = ListDevice([_press(3.0)]).open()
    wait_for_confirm(
        device, lambda f: DisplayState(human_force_n=f), tick_s=TICK_S, sleep=lambda s: None,
        display=display, plant=FakePlant(),
    )  # fmt: skip
    assert device.i == 3 and display.pumps == 3


def test_a_closed_window_is_reported_and_may_stop_the_wait() -> None:
    class ClosedError(Exception):
        pass

    def closed() -> None:
        raise ClosedError

    display = FakeDisplay(quit_at=1)
    device = ListDevice([_press(3.0)]).open()
    with pytest.raises(ClosedError):
        wait_for_confirm(
            device, lambda f: DisplayState(human_force_n=f), tick_s=TICK_S, sleep=lambda s: None,
            display=display, plant=FakePlant(), on_closed=closed,
        )  # fmt: skip
    assert device.i == 2


def test_without_a_close_handler_a_closed_window_does_not_stop_the_devices_confirm() -> None:
    display = FakeDisplay(quit_at=0)
    device = ListDevice([_press(3.0), _press(3.0), _press(3.0, confirm=True)]).open()
    wait_for_confirm(
        device, lambda f: DisplayState(human_force_n=f), tick_s=TICK_S, sleep=lambda s: None,
        display=display, plant=FakePlant(),
    )  # fmt: skip
    assert device.i == 3
