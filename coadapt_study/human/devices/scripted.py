"""A deterministic device that replays a force script: for tests, demos and reproducible pilot runs.

Time is ``t_s = k · tick_s`` for the k-th :meth:`read` since :meth:`open` (k = 0, 1, ...), never the wall
clock, so a replay gives the same commands however fast the loop runs.

The script is either a callable ``f(t_s) -> force_n`` or a CSV file with a header and columns
``t_s,force_n`` and optionally ``confirm,end_early,pause`` (``0``/``1``, ``true``/``false``, empty = 0):

- force: zero-order hold of the last row with ``t_s <= t`` (0 N before the first row, the last row's value
  after the end);
- buttons: a row with ``confirm=1`` is one press *event*, reported by the first read with ``t >= t_s`` of
  that row (events of rows passed between two reads are combined).

``t_s`` must strictly increase from 0 s or later. ``force_n`` is a press magnitude: a negative value is
refused (naming its line), and a value above the device's full scale ``force_max_n`` is clipped to it,
as the pad's stick is. Every :meth:`send_feedback`
value is appended to :attr:`ScriptedDevice.feedback_log`.
"""

from __future__ import annotations

import bisect
import csv
import io
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import HumanCommand, HumanDevice, full_scale_n
from coadapt_study.human.devices.kind import Argument, DeviceKind, required_tick
from coadapt_study.protocol.files import MAX_SCRIPT_BYTES, read_bounded_text

REQUIRED_COLUMNS = ("t_s", "force_n")
EVENT_COLUMNS = ("confirm", "end_early", "pause")
_TRUE = {"1", "true", "yes"}
_FALSE = {"", "0", "false", "no"}


@dataclass(frozen=True, slots=True)
class ScriptRow:
    """One row of a force script: time in s, force in N, button press events."""

    t_s: float
    force_n: float
    confirm: bool = False
    end_early: bool = False
    pause: bool = False


def load_force_script(path: str | Path) -> list[ScriptRow]:
    """Read and check a force-script CSV; :class:`DeviceError` names the file, line and column at fault."""
    path = Path(path)
    text = read_bounded_text(path, limit=MAX_SCRIPT_BYTES, what="force script", error=DeviceError)
    reader = csv.DictReader(io.StringIO(text, newline=""))
    try:
        header = [h.strip() for h in (reader.fieldnames or [])]
        for column in REQUIRED_COLUMNS:
            if column not in header:
                shown = ",".join(header) or "empty"
                raise DeviceError(f"{path}: missing column {column!r} (header: {shown})")
        unknown = sorted(set(header) - set(REQUIRED_COLUMNS) - set(EVENT_COLUMNS))
        if unknown:
            raise DeviceError(
                f"{path}: unknown column {unknown[0]!r} (allowed: t_s,force_n,confirm,end_early,pause)"
            )
        rows = [
            _parse_row(path, reader.line_num, {k.strip(): v for k, v in raw.items() if isinstance(k, str)})
            for raw in reader
        ]
    except csv.Error as exc:
        raise DeviceError(f"{path}: line {reader.line_num}: not a CSV force script ({exc})") from None
    if not rows:
        raise DeviceError(f"{path}: force script has no rows")
    for prev, row in itertools.pairwise(rows):
        if row.t_s <= prev.t_s:
            raise DeviceError(f"{path}: column 't_s' must strictly increase ({prev.t_s} then {row.t_s})")
    return rows


def _parse_row(path: Path, line: int, raw: dict[str, str | None]) -> ScriptRow:
    values: dict[str, float | bool] = {}
    for column in REQUIRED_COLUMNS:
        text = (raw.get(column) or "").strip()
        try:
            value = float(text)
        except ValueError:
            raise DeviceError(f"{path}: line {line}, column {column!r}: not a number ({text!r})") from None
        if not math.isfinite(value) or value < 0.0:
            what = "a time >= 0 s" if column == "t_s" else "a press force >= 0 N (a magnitude along -z)"
            raise DeviceError(f"{path}: line {line}, column {column!r}: must be {what}, got {text!r}")
        values[column] = value
    for column in EVENT_COLUMNS:
        text = (raw.get(column) or "").strip().lower()
        if text not in _TRUE | _FALSE:
            raise DeviceError(
                f"{path}: line {line}, column {column!r}: expected 0/1 or true/false ({text!r})"
            )
        values[column] = text in _TRUE
    return ScriptRow(**values)  # type: ignore[arg-type]


class ScriptedDevice(HumanDevice):
    """Replays ``script`` (a callable of time in s, or a CSV path) one agent tick per :meth:`read`.

    Args:
        script: ``f(t_s) -> force_n`` or the path of a force-script CSV (read at construction).
        force_max_n: upper force limit in N; script values are clipped to ``0 .. force_max_n``.
        tick_s: agent tick period in s (time advances by this per read).
    """

    #: A script, not a person: the session runs it as fast as the CPU allows.
    paced = False

    def __init__(
        self, script: Callable[[float], float] | str | Path, force_max_n: float, tick_s: float
    ) -> None:
        super().__init__()
        force_max_n = full_scale_n(force_max_n)
        if not (math.isfinite(tick_s) and tick_s > 0.0):
            raise DeviceError(f"tick_s must be > 0 s, got {tick_s}")
        self.force_max_n = float(force_max_n)
        self.tick_s = float(tick_s)
        self._func: Callable[[float], float] | None = None
        self._rows: list[ScriptRow] = []
        if callable(script):
            self._func = script
            self._label = getattr(script, "__name__", "function")
        else:
            self._rows = load_force_script(script)
            self._label = str(script)
        self._times = [r.t_s for r in self._rows]
        self._tick = 0
        self._next_event_row = 0
        #: Every intensity passed to :meth:`send_feedback`, in order.
        self.feedback_log: list[float] = []

    @property
    def name(self) -> str:
        """``scripted:<file or function name>``."""
        return f"scripted:{self._label}"

    @property
    def t_s(self) -> float:
        """Script time of the next read, s."""
        return self._tick * self.tick_s

    def _open(self) -> None:
        self._tick = 0
        self._next_event_row = 0

    def _close(self) -> None:
        pass

    def _read(self) -> HumanCommand:
        t = self.t_s
        self._tick += 1
        if self._func is not None:
            force = float(self._func(t))
            if math.isnan(force):
                raise DeviceError(f"{self.name}: script returned NaN at t_s={t}")
            return HumanCommand(force_n=min(self.force_max_n, max(0.0, force)))
        i = bisect.bisect_right(self._times, t + 1e-9 * self.tick_s) - 1  # rows at t_s <= t (tick rounding)
        force = self._rows[i].force_n if i >= 0 else 0.0
        events = dict.fromkeys(EVENT_COLUMNS, False)
        while self._next_event_row <= i:
            row = self._rows[self._next_event_row]
            for column in EVENT_COLUMNS:
                events[column] = events[column] or getattr(row, column)
            self._next_event_row += 1
        return HumanCommand(force_n=min(self.force_max_n, max(0.0, force)), **events)

    def _send_feedback(self, intensity: float) -> None:
        self.feedback_log.append(intensity)


#: this module's ``--device`` kind (collected by :mod:`coadapt_study.human.device_registry`)
KIND = DeviceKind(
    name="scripted",
    grammar="scripted:PATH.csv",
    argument=Argument.REQUIRED,
    description="press forces replayed from a file (`t_s,force_n` rows, N)",
    needs="the CSV file; advances one agent tick per read",
    needs_tick=True,
    factory=lambda arg, cfg, tick: ScriptedDevice(arg, cfg.force_max_n, required_tick(tick)),
)
