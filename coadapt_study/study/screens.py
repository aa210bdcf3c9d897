"""The task screens of a block (start, running, learning) and the wait for ✕ before an episode.

One home for what the participant window shows around the task, used by the session (``coadapt run``)
and the demo (``coadapt demo``):

- :class:`TaskScreens` builds the panel's :class:`~coadapt_study.display.state.DisplayState` for the
  three screens of a task block: *start* (``PROMPT_START``, the participant's input live), *running*
  (each drawn agent tick: own input, running dominance, contact) and *learning* (the PPO-update
  progress bar). The input bar is clipped to the device's full scale.
- :func:`wait_for_confirm` polls the device (and the window) until ✕, Enter or a click, drawing the start
  screen meanwhile.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from coadapt_study.display.state import PROMPT_LEARNING, PROMPT_RUNNING, PROMPT_START, DisplayState
from coadapt_study.human.devices.base import HumanDevice
from coadapt_study.human.percept import DisplayPercept
from coadapt_study.protocol.schema import Protocol
from coadapt_study.study.pages.inputs import start_pressed


def task_title(protocol: Protocol, task: int) -> str:
    """The task's display name, e.g. ``"Task 1: static press"``."""
    return f"Task {task}: {protocol.tasks.get(task).kind.replace('_', ' ')}"


@dataclass(frozen=True, slots=True)
class TaskScreens:
    """The screens of one task block.

    Attributes:
        title: the task line of the running screen (e.g. ``"Task 1: static press"``).
        heading: the task line of the start and learning screens (the session: ``"Task 1"``).
        episode_limit: the block's maximum number of human episodes (the episode counter's total).
        force_max_n: full scale of the input bar, N (the device's ``force_max_n``).
    """

    title: str
    heading: str
    episode_limit: int
    force_max_n: float

    @classmethod
    def for_block(cls, protocol: Protocol, task: int, episode_limit: int) -> TaskScreens:
        """A session's block: the running screen names the task kind, start and learning only its number."""
        fmax = protocol.human.device.force_max_n
        return cls(task_title(protocol, task), f"Task {task}", episode_limit, fmax)

    @classmethod
    def for_demo(cls, protocol: Protocol, task: int) -> TaskScreens:
        """The demo's single episode: every screen names the task kind."""
        title = task_title(protocol, task)
        return cls(title, title, 1, protocol.human.device.force_max_n)

    def _force(self, force_n: float) -> float:
        return min(force_n, self.force_max_n)

    def start(self, force_n: float, episode: int) -> DisplayState:
        """Before episode ``episode`` (0 = none yet): ``PROMPT_START`` with the input ``force_n`` (N)."""
        return DisplayState(
            human_force_n=self._force(force_n),
            force_max_n=self.force_max_n,
            episode=episode,
            episode_limit=self.episode_limit,
            task=self.heading,
            prompt=PROMPT_START,
        )

    def running(self, percept: DisplayPercept, episode: int) -> DisplayState:
        """One drawn agent tick of episode ``episode``: the participant's percept."""
        return DisplayState(
            human_force_n=self._force(percept.human_force_n),
            force_max_n=self.force_max_n,
            dominance=percept.dominance,
            episode=episode,
            episode_limit=self.episode_limit,
            task=self.title,
            prompt=PROMPT_RUNNING,
            contact=percept.contact,
        )

    def learning(self, progress: float, episode: int) -> DisplayState:
        """The PPO update after episode ``episode``, ``progress`` in [0, 1] done."""
        return DisplayState(
            force_max_n=self.force_max_n,
            episode=episode,
            episode_limit=self.episode_limit,
            task=self.heading,
            prompt=PROMPT_LEARNING,
            progress=progress,
        )


def wait_for_confirm(
    device: HumanDevice,
    start_state: Callable[[float], DisplayState],
    *,
    tick_s: float,
    sleep: Callable[[float], None],
    display: Any = None,
    plant: Any = None,
    on_frame: Callable[[Any], None] | None = None,
    on_closed: Callable[[], None] | None = None,
) -> None:
    """Poll ``device`` every ``tick_s`` s until its confirm button (or, with a window, Enter or a click).

    With a ``display`` every poll first draws ``start_state(force_n)`` over the scene of ``plant`` (its
    contact marker updated), ``force_n`` being the press read at the previous poll (0 N at first), and
    calls ``on_frame(display)`` (screenshots); then it reads the device and, unless that confirmed, the
    window's events (:func:`~coadapt_study.study.pages.inputs.start_pressed`). When the window was closed,
    ``on_closed()`` is called (it may raise to stop waiting; without it the wait goes on and the device's
    ✕ still starts).

    Args:
        device: an open device; its ``read()`` consumes its button events.
        start_state: the start screen for an input in N (e.g. ``lambda f: screens.start(f, episode)``).
        tick_s: poll period, s (the agent tick).
        sleep: ``sleep(seconds)`` (a session's pacing clock, or ``time.sleep``).
        display: a :class:`~coadapt_study.display.StudyDisplay`, or None (poll the device only).
        plant: the scene drawn (needed with ``display``), e.g. ``loop.plant``.
        on_frame: called with the display after each drawn start screen.
        on_closed: called when the window reports that it was closed.
    """

    force = 0.0
    while True:
        if display is not None:
            plant.update_marker()
            display.draw(plant.data, start_state(force))
            if on_frame is not None:
                on_frame(display)
        cmd = device.read()
        force = cmd.force_n
        if cmd.confirm:
            return
        if display is not None:
            if start_pressed(display):
                return
            if on_closed is not None and display.quit_requested:
                on_closed()
        sleep(tick_s)
