"""``coadapt bench serve``: N concurrent synthetic participants through ``coadapt serve`` over loopback.

A real server (the Starlette app on uvicorn, one worker process per session, real-time pacing) is
started on a free loopback port in a thread of this process, and N
:class:`~coadapt_study.serve.client.SyntheticClient` s take part at once, each seeing only what a browser
is sent. The session is the protocol's Task 1 block cut to ``episodes`` trials (the other blocks off, the
post-questionnaire after it), so a run costs about ``episodes`` x (task duration + PPO update) of wall
time however large N is, as long as the machine keeps up.

Per session it reports:

- the real-time factor the client saw (episode time advanced by the scene states over the wall time they
  took to arrive; 1.0 = the participant's clock);
- the p50 and p95 input-to-force latency (the page's send time to the agent tick that read it, plus the one
  agent tick of the unit delay until the physics applies it) and round-trip time, from the session's
  ``web_ticks.csv``;
- scene states delivered per second of episode (the page draws at its own rate from them);
- with ``uplink_delay_ms``, every client message leaves that much later (a slow network);
- the worker process's CPU seconds per wall second of the session (from ``RUSAGE_CHILDREN`` of the ended
  workers, divided evenly: they run the same work).

The event loop's and the clients' CPU share this process, so they are reported together and apart from
the workers'. Every session's data is then read by ``coadapt analyze`` (its output in a temporary
folder): ``analyze_ok`` says whether it succeeded.
"""

from __future__ import annotations

import math
import resource
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coadapt_study.recording.records import WEB_TICKS_FILE
from coadapt_study.serve.client import synthetic_client
from coadapt_study.serve.server import ServeOptions, load_online_protocol, make_server, synthetic_links
from coadapt_study.testing.ports import free_port


def session_sets(episodes: int) -> tuple[str, ...]:
    """The ``--set`` items of a benchmark session: Task 1 with ``episodes`` trials, then the post items."""
    return (
        f"study.blocks.0.max_episodes={episodes}",
        "study.blocks.0.questionnaire_after=post_task2",
        "study.blocks.1.selected_only=true",
    )


def _quantiles(values: pd.Series) -> dict[str, float | None]:
    v = values.dropna().to_numpy(dtype=float)
    if not len(v):
        return {"p50": None, "p95": None}
    return {"p50": round(float(np.quantile(v, 0.5)), 2), "p95": round(float(np.quantile(v, 0.95)), 2)}


def _latency(folder: Path, tick_s: float) -> dict[str, Any]:
    ticks = pd.read_csv(folder / WEB_TICKS_FILE)
    valid = ticks[ticks["seq"] >= 0]
    return {
        "input_to_force_ms": _quantiles(valid["read_ms"] - valid["client_send_ms"] + 1000.0 * tick_s),
        "rtt_ms": _quantiles(ticks["rtt_ms"]),
        "ticks": len(ticks),
    }


def bench_serve(
    sessions: int,
    episodes: int = 2,
    protocol_path: Path | None = None,
    data: Path | None = None,
    uplink_delay_ms: float = 0.0,
) -> dict[str, Any]:
    """Run the benchmark (see the module docstring); returns the JSON-able result."""
    sets = session_sets(episodes)
    protocol = load_online_protocol(protocol_path, sets)
    folder = Path(data) if data is not None else Path(tempfile.mkdtemp(prefix="coadapt-bench-serve-"))
    opts = ServeOptions(data=folder, protocol_path=protocol_path, overrides=sets, port=free_port())
    server = make_server(opts)
    thread = threading.Thread(target=server.run, daemon=True, name="bench-serve")
    thread.start()
    while not server.started:
        time.sleep(0.05)
    links = synthetic_links(opts, sessions)
    cpu0, child0, t0 = time.process_time(), resource.getrusage(resource.RUSAGE_CHILDREN), time.monotonic()

    def one(k: int) -> tuple[str, Any, float]:
        pid, url = links[k]
        start = time.monotonic()
        stats = synthetic_client(url, protocol, seed=k, uplink_delay_ms=uplink_delay_ms).run()
        return pid, stats, time.monotonic() - start

    with ThreadPoolExecutor(sessions) as pool:
        results = list(pool.map(one, range(sessions)))
    time.sleep(1.0)  # the workers' exits are joined by the hub
    server.should_exit = True
    thread.join(30)
    wall = time.monotonic() - t0
    child1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    worker_cpu = (child1.ru_utime + child1.ru_stime) - (child0.ru_utime + child0.ru_stime)
    tick_s = protocol.learning.tick_s
    per_session = []
    for pid, stats, session_wall in results:
        row: dict[str, Any] = {
            "participant": pid,
            "completed": "complete" in stats.end_text,
            "wall_s": round(session_wall, 1),
            "rtf": round(stats.rtf, 4) if not math.isnan(stats.rtf) else None,
            "fps_delivered": round(stats.fps, 1) if not math.isnan(stats.fps) else None,
            "worker_cpu_per_wall_s": round(worker_cpu / sessions / session_wall, 3),
        }
        if (folder / pid / WEB_TICKS_FILE).exists():
            row.update(_latency(folder / pid, tick_s))
        per_session.append(row)
    out = Path(tempfile.mkdtemp(prefix="coadapt-bench-serve-analysis-"))
    command = [sys.executable, "-m", "coadapt_study", "analyze", "--data", str(folder), "--out", str(out)]
    analyzed = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False)
    return {
        "sessions": sessions,
        "uplink_delay_ms": uplink_delay_ms,
        "episodes_per_session": episodes,
        "task_duration_s": protocol.tasks.get(1).duration_s,
        "per_session": per_session,
        "min_rtf": min((r["rtf"] or 0.0) for r in per_session),
        "event_loop_and_clients_cpu_per_wall_s": round((time.process_time() - cpu0) / wall, 3),
        "worker_cpu_s_total": round(worker_cpu, 1),
        "analyze_ok": analyzed.returncode == 0,
        "analyze_summary": analyzed.stdout.strip().splitlines()[-1]
        if analyzed.stdout.strip()
        else analyzed.stderr[-300:],
        "data": str(folder),
    }
