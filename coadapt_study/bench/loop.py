"""``coadapt bench loop``: the session's whole agent loop with the display on (env step + channel + draw).

The loop is the one a person's ``coadapt run`` runs: ``CoAdaptEnv(task, protocol,
human=HumanChannel(device, display=..., paced=True), loop=...)``, paced to the wall clock, the threaded
headless display, a synthetic participant as the device, and a fixed AI action (the demo's) instead of a
policy.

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

from coadapt_study.control.impedance import TickResult
from coadapt_study.display import StudyDisplay
from coadapt_study.display.state import running_state
from coadapt_study.human.channel import LATE_TOLERANCE, HumanChannel
from coadapt_study.human.device_registry import make_device
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.loop import ControlLoop, LoopStats
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.protocol.schema import Protocol
from coadapt_study.study.demo_episode import fixed_ai_action

#: Agent ticks run (and drawn) before timing starts: GL context, first text renders, caches.
WARMUP_TICKS = 5
#: The device of the benchmark (no person: as fast as the CPU allows, deterministic).
BENCH_DEVICE = "synthetic"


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
    """Run ``episodes`` Task-``task`` episodes of the session's paced loop with the display on; time them.

    The loop is a person's session: wall-clock pacing at the agent rate, the threaded display (frames
    dropped, never ticks), a synthetic participant as the device and a fixed AI action.

    Returns:
        ``real_time_factor``: simulated s per wall s of an episode (median over episodes; 1 = real time);
        ``late_tick_fraction``: ticks whose device read came more than ``LATE_TOLERANCE`` of a tick after
        its deadline, over all ticks; ``stalled_tick_fraction``: ticks more than a whole tick late (the
        schedule re-anchored); ``fps``: frames the display finished per wall second (median over
        episodes); ``frames``: frames finished in the timed episodes; ``frames_dropped``: snapshots the
        display skipped; ``input_to_force_ms``: median time
        from ``device.read()`` returning to the next tick's first control substep; ``render_ms``: the
        last MuJoCo scene render time; ``episode_s``: median wall time of one episode, s;
        ``compute_ms``: median time of a tick's work before it waits for its deadline.
    """

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    proto = protocol or shipped_protocol()
    tick_s = proto.learning.tick_s
    loop = TimedControlLoop(proto)
    latency_ms: list[float] = []
    compute_ms: list[float] = []
    episode_wall: list[float] = []
    episode_sim: list[float] = []
    episode_fps: list[float] = []
    frames = 0
    dc = proto.human.display
    with StudyDisplay(
        loop.plant.model, dc.width, dc.height, headless=True, render_scale=dc.render_scale, threaded=True
    ) as display:
        device = make_device(BENCH_DEVICE, proto.human.device, tick_s=tick_s)
        with device.open():
            channel = HumanChannel(
                device,
                proto.human.feedback,
                True,
                tick_s,
                paced=True,
                display=display,
                plant=loop.plant,
                draw_every=dc.draw_every,
                state_fn=running_state,
            )
            env = CoAdaptEnv(task, proto, human=channel, loop=loop)
            channel.begin_task(task)
            action = fixed_ai_action(env)
            env.reset(seed=0)
            for _ in range(WARMUP_TICKS):
                env.step(action)
            display.wait_for_frame()
            ticks0, late0, stalled0 = channel.ticks, channel.overrun_ticks, channel.late_ticks
            dropped0 = display.frames_dropped
            for ep in range(episodes):
                env.reset(seed=ep)
                frames0 = display.frames_drawn
                t_ep = time.perf_counter()
                for k in range(env.episode_steps):
                    read_at = channel.last_read_time if k > 0 else None
                    t0 = time.perf_counter()
                    _, _, terminated, truncated, _ = env.step(action)
                    if read_at is not None and loop.substeps_started_at is not None:
                        latency_ms.append(1e3 * (loop.substeps_started_at - read_at))
                        compute_ms.append(1e3 * (t0 - read_at))
                    if terminated or truncated:
                        break
                wall = time.perf_counter() - t_ep
                episode_wall.append(wall)
                episode_sim.append(loop.t)
                episode_fps.append((display.frames_drawn - frames0) / wall)
                frames += display.frames_drawn - frames0
            ticks = channel.ticks - ticks0
            late = channel.overrun_ticks - late0
            stalled = channel.late_ticks - stalled0
            dropped = display.frames_dropped - dropped0
            render_ms = display.last_timing.render_ms
            env.close()
    rtf = [sim / wall for sim, wall in zip(episode_sim, episode_wall, strict=True)]
    return {
        "real_time_factor": round(statistics.median(rtf), 4),
        "late_tick_fraction": round(late / ticks, 4) if ticks else 0.0,
        "stalled_tick_fraction": round(stalled / ticks, 4) if ticks else 0.0,
        "fps": round(statistics.median(episode_fps), 2),
        "frames": frames,
        "frames_dropped": dropped,
        "ticks": ticks,
        "late_tolerance_ms": round(1e3 * LATE_TOLERANCE * tick_s, 3),
        "input_to_force_ms": round(statistics.median(latency_ms), 4),
        "render_ms": round(render_ms, 3),
        "episode_s": round(statistics.median(episode_wall), 3),
        "episodes": episodes,
        "task": task,
        "tick_ms": round(1e3 * tick_s, 3),
        "paced": True,
    }
