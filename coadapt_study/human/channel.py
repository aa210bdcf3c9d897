"""``HumanChannel``: the one path by which any human device is connected to the env.

It implements the env's :class:`~coadapt_study.learning.human_seam.HumanForceSource`. At the end of
every agent tick the env calls :meth:`HumanChannel.after_step` with that tick's ``info``; the channel

1. computes the rumble (eq. 13 of ``info["force_error_n"]`` in the vibrotactile condition, else 0) and
   sends it to the device;
2. updates the running dominance (eq. 14 over ``feedback.dominance_window_s``) with
   ``info["f_ai_n"]`` and ``info["f_human_n"]``, and writes ``info["rumble"]`` and
   ``info["dominance_running"]`` back into ``info`` (the trainer records them);
3. builds the :class:`DisplayPercept` (what the participant's display shows: contact marker, own input,
   running dominance, episode time; never the force error or the measured force), draws it if a display
   is attached, and hands it to the device's ``observe`` (a no-op unless the device looks: the synthetic
   participant);
4. when paced, waits for the tick's deadline on a drift-corrected wall-clock schedule;
5. reads the device, accumulates its button events and returns the press force (N), which the env
   applies at the *next* tick (the unit delay).
"""

from __future__ import annotations

import time
from collections.abc import Callable, MutableMapping
from dataclasses import dataclass
from typing import Any

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import HumanDevice
from coadapt_study.human.feedback import RunningDominance, vibrotactile_intensity
from coadapt_study.human.percept import DisplayPercept
from coadapt_study.protocol.human import FeedbackConfig

#: A paced tick counts as late (``overrun_ticks``) when its read comes more than this fraction of a tick
#: after its deadline (2 ms at 50 Hz: far below what a person perceives, well above sleep jitter).
LATE_TOLERANCE = 0.1


@dataclass(frozen=True, slots=True)
class ChannelEvents:
    """Button events since the last :meth:`HumanChannel.consume_events`, and the device's presence."""

    confirm: bool = False
    end_early: bool = False
    pause: bool = False
    connected: bool = True


class HumanChannel:
    """Connects a :class:`HumanDevice` to :class:`~coadapt_study.learning.env.CoAdaptEnv` (see the module).

    Args:
        device: an open device (PS4 pad, keyboard, scripted, synthetic participant).
        feedback: eq. 13 parameters and the running-dominance window.
        vibrotactile: the condition has rumble; False sends 0 every tick (visual only).
        tick_s: agent tick period, s.
        paced: wait for each tick's wall-clock deadline (a person); False never sleeps.
        display: a :class:`~coadapt_study.display.StudyDisplay` to draw (needs ``plant``), or None.
        plant: the scene to draw (a :class:`~coadapt_study.sim.plant.MujocoPlant`, e.g.
            ``env.loop.plant``); its contact marker is updated before every drawn frame.
        draw_every: draw every n-th agent tick.
        state_fn: ``state_fn(percept) -> DisplayState``: what to draw for a percept (with episode counts,
            prompts; :func:`coadapt_study.display.state.running_state` draws the percept alone). Required
            with a display: the channel sits below the display and builds no display state itself.
        clock: monotonic clock, s (``time.perf_counter``; injectable for tests).
        sleep: ``sleep(seconds)`` (``time.sleep``; injectable for tests).

    Raises:
        DeviceError: ``tick_s`` or ``draw_every`` not positive, or a display without a plant or a
            ``state_fn``.
    """

    def __init__(
        self,
        device: HumanDevice,
        feedback: FeedbackConfig,
        vibrotactile: bool,
        tick_s: float,
        *,
        paced: bool = False,
        display: Any = None,
        plant: Any = None,
        draw_every: int = 1,
        state_fn: Callable[[DisplayPercept], Any] | None = None,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not tick_s > 0.0:
            raise DeviceError(f"tick_s must be > 0 s, got {tick_s}")
        if isinstance(draw_every, bool) or not isinstance(draw_every, int) or draw_every < 1:
            raise DeviceError(f"draw_every must be an int >= 1, got {draw_every!r}")
        if display is not None and plant is None:
            raise DeviceError("a display needs the plant to draw (pass plant=env.loop.plant)")
        if display is not None and state_fn is None:
            raise DeviceError(
                "a display needs state_fn (what to draw for a percept: display.state.running_state)"
            )
        self.device = device
        self.feedback = feedback
        self.vibrotactile = bool(vibrotactile)
        self.tick_s = float(tick_s)
        self.paced = bool(paced)
        self.display = display
        self.plant = plant
        self.draw_every = draw_every
        self.state_fn = state_fn
        self._clock = clock
        self._sleep = sleep
        self._dominance = RunningDominance.from_config(feedback, self.tick_s)
        #: ``clock()`` right after the last ``device.read()`` returned, s (for input-to-force latency).
        self.last_read_time: float | None = None
        #: The percept of the last tick (None before the first).
        self.last_percept: DisplayPercept | None = None
        #: Paced ticks that were more than one tick late (the schedule was re-anchored), since creation.
        self.late_ticks = 0
        #: Paced ticks whose device read came more than ``LATE_TOLERANCE`` of a tick after its deadline
        #: (late at all, by the schedule's own measure), since creation.
        self.overrun_ticks = 0
        #: Ticks handled since creation.
        self.ticks = 0
        #: Called as ``on_tick(info)`` every tick after the display was drawn (``info`` holds the rumble and
        #: the running dominance): the experimenter's live view, screenshots of the task screen.
        self.on_tick: Callable[[MutableMapping[str, Any]], None] | None = None
        self._confirm = self._end_early = self._pause = False
        self._connected = True
        self._t0: float | None = None
        self._k = 0
        self._last_force = 0.0

    # -- HumanForceSource ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Episode start: forget the dominance window, restart the schedule, tell the device."""
        self._dominance.reset()
        self._t0 = self._clock()
        self._k = 0
        self._last_force = 0.0
        self.device.new_episode()

    def after_step(self, info: MutableMapping[str, Any]) -> float:
        """Feedback, display and device read for this tick; returns the press (N) for the next tick.

        Writes ``info["rumble"]`` (0..1) and ``info["dominance_running"]`` (0..1) into ``info``.
        """
        rumble = vibrotactile_intensity(info["force_error_n"], self.feedback) if self.vibrotactile else 0.0
        self.device.send_feedback(rumble)
        dominance = self._dominance.update(info["f_ai_n"], info["f_human_n"])
        info["rumble"] = rumble
        info["dominance_running"] = dominance
        percept = DisplayPercept(
            contact=bool(info["contact"]),
            human_force_n=self._last_force,
            dominance=dominance,
            t_s=float(info["t_s"]),
            step=int(info["step"]),
        )
        self.last_percept = percept
        if self.display is not None and percept.step % self.draw_every == 0:
            self._draw(percept)
        if self.on_tick is not None:
            self.on_tick(info)
        self.device.observe(percept)
        if self.paced:
            self._wait_for_deadline()
        cmd = self.device.read()
        self.last_read_time = self._clock()
        self.ticks += 1
        self._confirm |= cmd.confirm
        self._end_early |= cmd.end_early
        self._pause |= cmd.pause
        self._connected = cmd.connected
        self._last_force = cmd.force_n
        return cmd.force_n

    # -- session runner hooks -------------------------------------------------------------------------
    def consume_events(self) -> ChannelEvents:
        """Button events accumulated since the last call (then cleared), and whether the device is present."""
        ev = ChannelEvents(self._confirm, self._end_early, self._pause, self._connected)
        self._confirm = self._end_early = self._pause = False
        return ev

    def begin_task(self, task: int) -> None:
        """Tell the device that task ``task`` starts (the synthetic participant keeps per-task memory)."""
        self.device.begin_task(task)

    # -- internals ------------------------------------------------------------------------------------
    def _wait_for_deadline(self) -> None:
        """Sleep until ``t0 + k·tick_s``; more than one tick late: re-anchor and count it."""
        if self._t0 is None:
            self._t0 = self._clock()
        self._k += 1
        deadline = self._t0 + self._k * self.tick_s
        now = self._clock()
        if now < deadline:
            self._sleep(deadline - now)
            now = self._clock()  # a sleep that overshoots makes the tick late too
        if now - deadline > LATE_TOLERANCE * self.tick_s:
            self.overrun_ticks += 1
        if now - deadline > self.tick_s:
            self.late_ticks += 1
            self._t0 = now - self._k * self.tick_s

    def _draw(self, percept: DisplayPercept) -> None:
        self.plant.update_marker()
        self.display.draw(self.plant.data, self.state_fn(percept))
