"""Frame timing of the live display inside the agent loop (helper of the loop benchmark).

Each frame runs one agent tick of physics (20 steps of 1 ms under the impedance controller, the 50 Hz
agent tick of the paper), then draws the scene and the panel headless. The loop is what the session
runner does with the display on, so ``fps`` includes the physics; ``physics_ms`` tells how much of it.
"""

from __future__ import annotations

import math
import statistics
import time

from coadapt_study.display.demo import build_demo_scene
from coadapt_study.display.state import PROMPT_RUNNING, DisplayState
from coadapt_study.display.window import StudyDisplay

#: Physics steps per drawn frame: a 50 Hz agent tick at 1 kHz physics.
STEPS_PER_FRAME = 20
#: Frames drawn before timing starts (context warm-up, first text renders).
WARMUP_FRAMES = 3


def measure_display_fps(
    seconds: float = 3.0, *, width: int = 1280, height: int = 720, render_scale: float = 1.0
) -> dict[str, float]:
    """Draw frames of the pressed-down demo scene for ``seconds`` s (wall time) and time them.

    Args:
        seconds: timed duration, s (after the warm-up frames).
        width, height: window size, px.
        render_scale: scene render size as a fraction of its on-screen size (see ``StudyDisplay``).

    Returns:
        ``fps``: frames per second from the median frame time (physics + render + compose);
        ``render_ms``: median MuJoCo scene render time; ``compose_ms``: median panel drawing time;
        ``physics_ms``: median time of the 20 physics steps; ``frames``: frames timed.
    """

    scene = build_demo_scene(in_contact=True, settle_steps=300)
    plant = scene.plant
    frame_s: list[float] = []
    render_ms: list[float] = []
    compose_ms: list[float] = []
    physics_ms: list[float] = []
    with StudyDisplay(plant.model, width, height, headless=True, render_scale=render_scale) as display:
        i = 0
        t_end = math.inf
        while True:
            t0 = time.perf_counter()
            scene.step(STEPS_PER_FRAME)
            t1 = time.perf_counter()
            force = 50.0 + 30.0 * math.sin(0.1 * i)
            state = DisplayState(
                human_force_n=force,
                dominance=0.5 + 0.4 * math.sin(0.05 * i),
                episode=3,
                episode_limit=10,
                task="Task 1: static press",
                prompt=PROMPT_RUNNING,
                contact=True,
            )
            display.draw(plant.data, state)
            t2 = time.perf_counter()
            i += 1
            if i == WARMUP_FRAMES:
                t_end = t2 + seconds
            elif i > WARMUP_FRAMES:
                frame_s.append(t2 - t0)
                physics_ms.append(1e3 * (t1 - t0))
                render_ms.append(display.last_timing.render_ms)
                compose_ms.append(display.last_timing.compose_ms)
                if t2 >= t_end:
                    break
    return {
        "fps": 1.0 / statistics.median(frame_s),
        "render_ms": statistics.median(render_ms),
        "compose_ms": statistics.median(compose_ms),
        "physics_ms": statistics.median(physics_ms),
        "frames": float(len(frame_s)),
    }
