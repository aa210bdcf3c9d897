"""``coadapt bench control``: the cost of one control tick against a bare ``mj_step``.

Both are measured in the same run, on the same scene, in the same state (the tool pressing on the
table in Task 1), in interleaved batches so machine noise hits both alike; medians are reported.

- ``mj_step_us``: a bare ``mujoco.mj_step``; ``tick_us``: one step of ``ControlLoop.substeps`` (the
  controller's hot path -- Pinocchio's routines and the compiled kernel, reference included -- then
  ``mj_step``); ``ratio`` = tick_us / mj_step_us; ``controller_us``: the hot-path controller tick alone;
  ``numpy_tick_us``: the numpy reference controller plus ``mj_step``, for comparison.

First-step latency (:func:`bench_first_step`): a fresh Python process builds a ``ControlLoop``, resets it
and times its first ``substeps(1)``, which is where numba compiles or loads the kernels.
``first_step_cold_s``: with an empty kernel cache (``NUMBA_CACHE_DIR`` = a new empty folder), i.e.
compiling; ``first_step_warm_s``: a second process on the cache the first one wrote. Medians over
``first_step_runs`` such pairs; ``first_step_warm_cache_hits`` is the number of kernels the warm process
loaded from the cache (0 would mean it compiled again).
"""

from __future__ import annotations

import json
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from coadapt_study.control.impedance_reference import NumpyOperationalSpaceImpedance
from coadapt_study.loop import ControlLoop
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.protocol.schema import Protocol

#: Run in a fresh process: the pickled protocol on stdin, one JSON object out.
_FIRST_STEP_SCRIPT = """
import json, pickle, sys, time
from coadapt_study.control.kernel import tick as kernels
from coadapt_study.loop import ControlLoop
loop = ControlLoop(pickle.loads(sys.stdin.buffer.read()))
loop.reset(1)
t0 = time.perf_counter()
loop.substeps(1)
first = time.perf_counter() - t0
print(json.dumps({"first_step_s": first, "cache_dir": kernels.kernel_cache_dir(),
                  "cache_hits": sum(kernels.osc_tick.stats.cache_hits.values())}))
"""


def _first_step_in_fresh_process(protocol: Protocol, cache_dir: str) -> dict[str, Any]:
    """Time the first control step of a fresh process whose numba cache is ``cache_dir``."""
    package_root = str(Path(__file__).resolve().parents[2])  # the folder holding ``coadapt_study``
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    res = subprocess.run(
        [sys.executable, "-c", _FIRST_STEP_SCRIPT],
        input=pickle.dumps(protocol),
        capture_output=True,
        env=env,
        check=False,
    )
    if res.returncode != 0:
        tail = res.stderr.decode(errors="replace").strip().splitlines()[-1:] or ["(no error output)"]
        raise RuntimeError(f"first-step benchmark process failed: {tail[0]}")
    return json.loads(res.stdout.decode().strip().splitlines()[-1])


def bench_first_step(protocol: Protocol | None = None, runs: int = 3) -> dict[str, Any]:
    """Median first-step latency (s) of a fresh process, cold vs warm kernel cache (module docstring)."""
    proto = protocol or shipped_protocol()
    cold, warm, hits = [], [], []
    for _ in range(runs):
        with tempfile.TemporaryDirectory(prefix="coadapt-numba-") as cache_dir:
            cold.append(_first_step_in_fresh_process(proto, cache_dir)["first_step_s"])
            w = _first_step_in_fresh_process(proto, cache_dir)
            warm.append(w["first_step_s"])
            hits.append(w["cache_hits"])
    return {
        "first_step_cold_s": round(statistics.median(cold), 4),
        "first_step_warm_s": round(statistics.median(warm), 4),
        "first_step_warm_cache_hits": min(hits),
        "first_step_runs": runs,
    }


def _settle_in_contact(loop: ControlLoop, press_n: float) -> None:
    loop.reset(1)
    F = np.zeros(6)
    F[2] = -press_n
    loop.set_command(F)
    loop.substeps(1500)


def bench_control(
    protocol: Protocol | None = None,
    batches: int = 15,
    batch_ticks: int = 1000,
    press_n: float = 250.0,
    first_step_runs: int = 3,
) -> dict[str, Any]:
    """Median per-call times in microseconds and derived ratios, and (``first_step_runs`` > 0) the
    first-step latency of fresh processes, cold vs warm kernel cache (see the module docstring)."""
    proto = protocol or shipped_protocol()
    loop = ControlLoop(proto)
    _settle_in_contact(loop, press_n)
    plant = loop.plant
    m, d = plant.model, plant.data
    snap_q, snap_v = d.qpos.copy(), d.qvel.copy()
    snap_t, snap_warm = d.time, d.qacc_warmstart.copy()
    tau_hold = loop.last.tau.copy()
    snap_loop_t = loop.t
    numpy_ctl = NumpyOperationalSpaceImpedance(loop.dynamics, proto.controller, proto.robot.torque_limits_nm)

    def restore() -> None:
        d.qpos[:], d.qvel[:], d.time = snap_q, snap_v, snap_t
        d.qacc_warmstart[:] = snap_warm
        d.qfrc_applied[:7] = tau_hold
        loop.t = snap_loop_t
        mujoco.mj_forward(m, d)

    def time_bare() -> float:
        restore()
        t0 = time.perf_counter()
        for _ in range(batch_ticks):
            mujoco.mj_step(m, d)
        return (time.perf_counter() - t0) / batch_ticks * 1e6

    def time_tick() -> float:
        restore()
        t0 = time.perf_counter()
        loop.substeps(batch_ticks)
        return (time.perf_counter() - t0) / batch_ticks * 1e6

    def time_controller_only() -> float:
        restore()
        tick, t = loop.controller.tick, loop.t
        t0 = time.perf_counter()
        for _ in range(batch_ticks):
            tick(t)
        return (time.perf_counter() - t0) / batch_ticks * 1e6

    def time_numpy_tick() -> float:
        restore()
        q, v = plant.q, plant.qd
        traj, F, dt = loop.trajectory, loop.F_ext, loop.dt
        t = loop.t
        n = max(batch_ticks // 4, 50)
        t0 = time.perf_counter()
        for _ in range(n):
            r = numpy_ctl.torque(q, v, traj.sample(t), F)
            plant.step(r.tau)
            t += dt
        return (time.perf_counter() - t0) / n * 1e6

    time_tick()  # warm-up (compiles the kernel if the cache is cold)
    bare, tick, ctrl, naive = [], [], [], []
    for _ in range(batches):
        bare.append(time_bare())
        tick.append(time_tick())
        ctrl.append(time_controller_only())
        naive.append(time_numpy_tick())
    restore()
    loop.substeps(200)
    mj = statistics.median(bare)
    tk = statistics.median(tick)
    nv = statistics.median(naive)
    first = bench_first_step(proto, first_step_runs) if first_step_runs > 0 else {}
    return {
        "mj_step_us": round(mj, 3),
        "tick_us": round(tk, 3),
        "ratio": round(tk / mj, 3),
        "real_time_factor": round((loop.dt * 1e6) / tk, 2),
        "controller_us": round(statistics.median(ctrl), 3),
        "numpy_tick_us": round(nv, 3),
        "numpy_ratio": round(nv / mj, 3),
        "contact_force_n": round(plant.contact_force()[0], 2),
        "batches": batches,
        "batch_ticks": batch_ticks,
        "timestep_s": loop.dt,
        **first,
    }
