"""One demo episode with the display and the rumble, on the session's path, no training (``coadapt demo``).

The episode runs exactly as in ``coadapt run``: ``CoAdaptEnv(task, protocol, human=HumanChannel(device,
...), loop=shared_loop)``, with the display drawn by the channel. Only the policy differs: a fixed,
untrained AI action presses
:data:`FIXED_AI_PRESS_N` (stiffness action 0 = mid-range), so the contact
force depends visibly on what the human adds. A person's device (one that declares itself ``paced``:
ps4, keyboard) is paced at wall clock and waits for the confirm button, drawing the session's start
screen (:func:`~coadapt_study.study.screens.wait_for_confirm`); the synthetic participant runs as fast as
the CPU allows, headless unless a display or a screenshot is asked for. The panel shows the session's
screens (:class:`~coadapt_study.study.screens.TaskScreens`) for a block of one episode.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from coadapt_study.display import StudyDisplay
from coadapt_study.display.errors import DisplayError
from coadapt_study.errors import CoadaptError, DeviceError
from coadapt_study.human.channel import HumanChannel
from coadapt_study.human.device_registry import make_device
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.trace import EpisodeTrace
from coadapt_study.loop import ControlLoop
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.study.screens import TaskScreens, wait_for_confirm

#: Seed of the demo episode's reset (start offset noise).
DEMO_SEED = 0
#: The fixed AI press of ``coadapt demo`` and of ``coadapt bench loop``, N: the middle of the action
#: range, where an untrained policy presses. At the mid-range stiffness it makes no contact in the
#: paper's regime (docs/regime.md): the participant must add ~40 N to touch and ~100 N to reach the
#: 68 N reference.
FIXED_AI_PRESS_N = 150.0
#: The fixed normalised z-stiffness action (0 = the middle of the protocol's range).
FIXED_STIFFNESS_ACTION = 0.0


def fixed_ai_action(env: Any, press_n: float = FIXED_AI_PRESS_N) -> np.ndarray:
    """A constant normalised action for ``env`` (a CoAdaptEnv): press ``press_n`` N, z stiffness
    :data:`FIXED_STIFFNESS_ACTION`, everything else mid-range (Task 3: 0 N lateral force)."""
    action = np.zeros(env.actions.dim, dtype=np.float32)
    action[env.actions.press_index] = env.actions.normalised_press(press_n)
    action[-1] = FIXED_STIFFNESS_ACTION  # z stiffness: the last entry in both layouts
    return action


class DemoCancelledError(CoadaptError):
    """The participant closed the demo window."""


@dataclass(frozen=True, slots=True)
class DemoResult:
    """What the demo episode did (forces in N; dominance 0 = human, 1 = robot; rumble in 0..1)."""

    task: int
    device: str
    steps: int
    sim_s: float
    wall_s: float
    force_mae_n: float
    force_mae_ratio: float
    f_human_mean_n: float
    f_ai_n: float
    dominance: float
    rumble_mean: float
    vibrotactile: bool
    ended_early: bool
    screenshot: Path | None
    screenshot_in_contact: bool


def run_demo(
    device_spec: str,
    *,
    protocol_path: Path | None = None,
    task: int = 1,
    screenshot: Path | None = None,
    display: bool | None = None,
    vibrotactile: bool = True,
    say: Callable[[str], None] = print,
) -> DemoResult:
    """Run one demo episode (see the module docstring).

    Args:
        device_spec: a ``--device`` spec (:data:`~coadapt_study.human.device_registry.DEVICE_KINDS`).
        protocol_path: protocol YAML (default: the repository's).
        task: 1, 2 or 3.
        screenshot: save one display frame (in contact, from the middle of the episode on) as PNG.
        display: show the window; None = on for a person's device, off otherwise.
        vibrotactile: rumble on (eq. 13) or the visual-only condition.
        say: where the prompts go.

    Raises:
        CoadaptError: bad protocol, device spec or screenshot path; the device or display cannot start.
    """

    if screenshot is not None and Path(screenshot).suffix.lower() != ".png":
        raise DisplayError(f"--screenshot must end in .png, got {screenshot}")
    protocol = load_protocol(protocol_path)
    tick_s = protocol.learning.tick_s
    device = make_device(device_spec, protocol.human.device, tick_s=tick_s)  # validates the spec first
    person = device.paced
    show = person if display is None else display
    if device.needs_window and not show:
        raise DeviceError(f"device {device_spec!r} reads keys through the display window; drop --no-display")

    loop = ControlLoop(protocol)
    screens = TaskScreens.for_demo(protocol, task)
    with ExitStack() as stack:
        view = None
        if show or screenshot is not None:
            dc = protocol.human.display
            view = StudyDisplay(
                loop.plant.model,
                dc.width,
                dc.height,
                headless=None if show else True,
                render_scale=dc.render_scale,
            )
            stack.callback(view.close)
        channel = HumanChannel(
            device,
            protocol.human.feedback,
            vibrotactile,
            tick_s,
            paced=person,
            display=view,
            plant=loop.plant if view is not None else None,
            state_fn=lambda percept: screens.running(percept, 1),
        )
        env = CoAdaptEnv(task, protocol, human=channel, loop=loop)
        stack.callback(env.close)
        device.open()
        stack.callback(device.close)
        channel.begin_task(task)
        if person:
            loop.reset(task)  # show the start pose while waiting
            say(f"Task {task} demo: press X (cross) / the confirm key to start")
            wait_for_confirm(
                device,
                lambda force: screens.start(force, 0),
                tick_s=tick_s,
                sleep=time.sleep,
                display=view,
                plant=loop.plant,
                on_closed=_cancelled,
            )
        action = fixed_ai_action(env)
        env.reset(seed=DEMO_SEED)
        trace = EpisodeTrace()
        middle = env.episode_steps // 2
        shot_path: Path | None = None
        shot_contact = False
        ended_early = False
        t0 = time.perf_counter()
        for k in range(env.episode_steps):
            _, _, terminated, truncated, info = env.step(action)
            trace.add(info)
            if view is not None:
                view.pump()
                if view.quit_requested:
                    _cancelled()
                if screenshot is not None and shot_path is None and k >= middle and info["contact"]:
                    shot_path, shot_contact = view.screenshot(screenshot), True
            if channel.consume_events().end_early:
                ended_early = True
                break
            if terminated or truncated:
                break
        wall = time.perf_counter() - t0
        if screenshot is not None and shot_path is None and view is not None:
            shot_path = view.screenshot(screenshot)  # never in contact after the middle: the last frame
        device.send_feedback(0.0)
    s = trace.summary()
    return DemoResult(
        task=task,
        device=device_spec,
        steps=s.steps,
        sim_s=s.steps * tick_s,
        wall_s=wall,
        force_mae_n=s.force_mae_n,
        force_mae_ratio=s.force_mae_ratio,
        f_human_mean_n=s.f_human_mean_n,
        f_ai_n=s.f_ai_mean_n,
        dominance=s.dominance,
        rumble_mean=float(np.mean(trace.array("rumble"))),
        vibrotactile=vibrotactile,
        ended_early=ended_early,
        screenshot=shot_path,
        screenshot_in_contact=shot_contact,
    )


def _cancelled() -> None:
    raise DemoCancelledError("demo cancelled: the window was closed")


def format_summary(r: DemoResult) -> list[str]:
    """The summary lines printed at the end of the demo."""
    lines = [
        f"demo: task {r.task}, device {r.device}, {r.steps} ticks ({r.sim_s:.2f} s simulated, "
        f"{r.wall_s:.2f} s wall)" + (", ended early" if r.ended_early else ""),
        f"  force MAE vs reference: {r.force_mae_n:.1f} N ({100 * r.force_mae_ratio:.1f} % of the reference)",
        f"  mean human force: {r.f_human_mean_n:.1f} N (fixed AI press {r.f_ai_n:.1f} N)",
        f"  dominance: {r.dominance:.2f} (0 = human, 1 = robot)",
        f"  rumble mean: {r.rumble_mean:.2f}" + ("" if r.vibrotactile else " (visual only: rumble off)"),
    ]
    if r.screenshot is not None:
        where = "" if r.screenshot_in_contact else " (not in contact)"
        lines.append(f"  screenshot: {r.screenshot}{where}")
    return lines
