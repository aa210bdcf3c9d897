"""A web session's latency record: one ``web_ticks.csv`` row per agent tick of a human episode, and the
quantiles the manifest carries.

Rows (:data:`~coadapt_study.recording.records.WEB_TICK_COLUMNS`) come from the
:class:`~coadapt_study.human.devices.web.WebDevice`'s samples; they are buffered for the episode in flight
and appended (fsynced) when the next episode starts or the session ends, so that, like the episode's steps,
a crash loses at most the episode in flight.

Input-to-force latency of a tick is ``read_ms - client_send_ms`` plus the one agent tick of the unit delay
until the physics applies it; ``read_ms - server_recv_ms`` is the time the newest input waited on the
server for its tick (at most one tick at the agent rate).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coadapt_study.human.devices.web import TickSample
from coadapt_study.recording.atomic import append_line
from coadapt_study.recording.records import WEB_TICK_COLUMNS, WEB_TICKS_FILE

#: The quantiles of the manifest's latency summary.
QUANTILES = (0.5, 0.95, 0.99)


def _cell(value: float | int) -> str:
    if isinstance(value, float):
        return "" if not math.isfinite(value) else f"{value:.3f}"
    return str(value)


class LatencyLog:
    """Buffers one episode's samples and appends them to ``folder/web_ticks.csv``.

    Args:
        session: the participant's session number (a resumed participant has several).
    """

    def __init__(self, session: int) -> None:
        self.session = session
        self.folder: Path | None = None
        self._rows: list[str] = []

    def add(self, task: int, episode: int, sample: TickSample) -> None:
        """One agent tick's sample."""
        values = (
            self.session,
            task,
            episode,
            sample.applied_step,
            sample.seq,
            sample.client_send_ms,
            sample.server_recv_ms,
            sample.read_ms,
            sample.rtt_ms,
        )
        self._rows.append(",".join(_cell(v) for v in values))

    def flush(self) -> None:
        """Append the buffered rows (no-op before the participant folder exists)."""
        if self.folder is None or not self._rows:
            return
        path = self.folder / WEB_TICKS_FILE
        rows, self._rows = self._rows, []
        header = ",".join(WEB_TICK_COLUMNS)
        append_line(path, "\n".join(rows[:1]), header=header)
        for row in rows[1:]:
            append_line(path, row)

    def discard(self) -> None:
        """Forget the episode in flight (it is redone)."""
        self._rows.clear()


def latency_summary(folder: Path, tick_s: float) -> dict[str, Any]:
    """Quantiles (ms) of round-trip time, input-to-force latency and server wait over ``web_ticks.csv``."""
    path = folder / WEB_TICKS_FILE
    if not path.exists():
        return {}
    ticks = pd.read_csv(path)
    valid = ticks[ticks["seq"] >= 0]
    out: dict[str, Any] = {"ticks": len(ticks), "ticks_without_input": int((ticks["seq"] < 0).sum())}
    series = {
        "rtt_ms": ticks["rtt_ms"],
        "input_to_force_ms": valid["read_ms"] - valid["client_send_ms"] + 1000.0 * tick_s,
        "server_wait_ms": valid["read_ms"] - valid["server_recv_ms"],
    }
    for name, values in series.items():
        v = values.dropna().to_numpy(dtype=float)
        out[name] = (
            {f"p{round(100 * q)}": round(float(np.quantile(v, q)), 2) for q in QUANTILES} if len(v) else {}
        )
    return out
