"""``coadapt bench loop``: the session's whole agent loop with the display on (env step + channel + draw).

The loop is the one ``coadapt run`` and ``coadapt demo`` run: ``CoAdaptEnv(task, protocol,
human=HumanChannel(device, display=...), loop=...)``, unpaced, a synthetic participant as the device, a
headless display drawn every agent tick, and a fixed AI action (the demo's) instead of a policy.

Input-to-force latency: the channel stamps ``last_read_time`` when ``device.read()`` returns at the end
of tick k; the env applies that force at tick k+1. A :class:`TimedControlLoop` (a subclass used only
here) stamps the moment tick k+1's first control substep starts; the latency is the difference. It
does not depend on pacing: a paced channel waits *before* it reads, so the path from the read to the
controller is the same.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from coadapt_study.control.impedance import TickResult
from coadapt_study.loop import ControlLoop, LoopStats
from coadapt_study.protocol.schema import Protocol

#: Agent ticks run (and drawn) before timing starts: GL context, first text renders, caches.
WARMUP_TICKS = 5
#: The device of the benchmark (no person: as fast as the CPU allows, deterministic).
BENCH_DEVICE = "synthetic"
#: The fixed AI press of the benchmark and of ``coadapt demo``, N: the middle of the action range, where
#: an untrained policy presses. At the mid-range stiffness it makes no contact in the paper's regime
#: (docs/regime.md): the participant must add ~40 N to touch and ~100 N to reach the 68 N reference.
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


class TimedControlLoop(ControlLoop):
    """A :class:`ControlLoop` that stamps (``time.perf_counter``) when each batch of substeps starts."""

    def __init__(self, protocol: Protocol) -> None:
        super().__init__(protocol)
        #: ``perf_counter()`` at the start of the last :meth:`substeps` call, s (None before the first).
        self.substeps_started_at: float | None = None

    def substeps(self, n: int, stats: LoopStats | None = None) -> TickResult:
        """Stamp the start, then run the ``n`` control ticks."""
        self.substeps_started_at = time.perf_counter()
        return super().substeps(n, stats)


def bench_loop(protocol: Protocol | None = None, episodes: int = 1, task: int = 1) -> dict[str, Any]:
    """Run ``episodes`` Task-``task`` episodes of the full loop with a headless display and time them.

    Returns:
        ``fps``: display frames per second (one frame per agent tick, physics included), from the median
        tick time; ``real_time_factor``: simulated s per wall s of an episode (median over episodes);
        ``input_to_force_ms``: median time from ``device.read()`` returning to the next tick's first
        control substep; ``frames``: frames timed; ``episode_s``: median wall time of one episode, s;
        ``render_ms``: median MuJoCo scene render time per frame; ``tick_ms``: median wall time per tick.
    """
    from coadapt_study.display import StudyDisplay
    from coadapt_study.human.channel import HumanChannel
    from coadapt_study.human.devices import make_device
    from coadapt_study.learning.env import CoAdaptEnv

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    proto = protocol or Protocol()
    agent_dt = 1.0 / proto.learning.agent_rate_hz
    loop = TimedControlLoop(proto)
    tick_s: list[float] = []
    render_ms: list[float] = []
    latency_ms: list[float] = []
    episode_wall: list[float] = []
    episode_sim: list[float] = []
    dc = proto.human.display
    with StudyDisplay(
        loop.plant.model, dc.width, dc.height, headless=True, render_scale=dc.render_scale
    ) as display:
        device = make_device(BENCH_DEVICE, proto.human.device, tick_s=agent_dt)
        with device.open():
            channel = HumanChannel(
                device, proto.human.feedback, True, agent_dt, paced=False, display=display, plant=loop.plant
            )
            env = CoAdaptEnv(task, proto, human=channel, loop=loop)
            channel.begin_task(task)
            action = fixed_ai_action(env)
            env.reset(seed=0)
            for _ in range(WARMUP_TICKS):
                env.step(action)
            for ep in range(episodes):
                env.reset(seed=ep)
                t_ep = time.perf_counter()
                for k in range(env.episode_steps):
                    read_at = channel.last_read_time if k > 0 else None
                    t0 = time.perf_counter()
                    _, _, terminated, truncated, _ = env.step(action)
                    t1 = time.perf_counter()
                    tick_s.append(t1 - t0)
                    render_ms.append(display.last_timing.render_ms)
                    if read_at is not None and loop.substeps_started_at is not None:
                        latency_ms.append(1e3 * (loop.substeps_started_at - read_at))
                    if terminated or truncated:
                        break
                episode_wall.append(time.perf_counter() - t_ep)
                episode_sim.append(loop.t)
            env.close()
    median_tick = statistics.median(tick_s)
    rtf = [sim / wall for sim, wall in zip(episode_sim, episode_wall, strict=True)]
    return {
        "fps": round(1.0 / median_tick, 2),
        "real_time_factor": round(statistics.median(rtf), 3),
        "input_to_force_ms": round(statistics.median(latency_ms), 4),
        "frames": len(tick_s),
        "episode_s": round(statistics.median(episode_wall), 3),
        "render_ms": round(statistics.median(render_ms), 3),
        "tick_ms": round(1e3 * median_tick, 3),
        "episodes": episodes,
        "task": task,
        "agent_dt_ms": round(1e3 * agent_dt, 3),
    }
