"""The grid of ``coadapt sweep``: ``--grid KEY=V1,V2,...`` axes, their cells and each cell's protocol.

A key is the dotted path of a protocol field (as ``--set``), or the derived ``regime.human_share``
(:mod:`coadapt_study.regime.human_share`): the share of the force the untrained mean action lacks that
the human's full press supplies, which sets each task's ``z_offset_m`` (and the controller's error bound
where it must follow); the values it resolves to are written into the cell's protocol as overrides. A
key ``personas.NAME.SECTION.FIELD`` is a field of the synthetic participant's persona file
(:mod:`coadapt_study.protocol.persona_overrides`; ``NAME`` ``all`` for every persona), such as
``personas.all.learning.prior_guess_mean_n``, the first guess of the needed press. A
cell is one combination of the axes' values. Its protocol is the sweep's protocol with the sweep's
``--set`` overrides and the cell's values written in, validated by the schema like a file, so a bad
value is a one-line error naming the key and value before anything runs.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

from coadapt_study.errors import ProtocolError, shown
from coadapt_study.protocol.files import parse_yaml
from coadapt_study.protocol.overrides import parse_override
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.regime.human_share import KEY as HUMAN_SHARE
from coadapt_study.regime.human_share import apply_human_share

#: Grid keys that are not protocol fields but are resolved to protocol fields per cell.
DERIVED_KEYS = (HUMAN_SHARE,)
#: Characters a value may not contain (it names the cell's folder): path separators, quotes and every
#: control character.
_UNSAFE = set('/\\"') | {chr(c) for c in range(32)} | {chr(127)}
#: Longest cell folder name, bytes (a file name's limit on Linux and macOS file systems).
MAX_CELL_NAME_BYTES = 255
#: Fields that name a protocol and change nothing it runs: an axis over them alone is refused.
NAMING_FIELDS = ("name", "version")


@dataclass(frozen=True, slots=True)
class GridAxis:
    """One ``--grid KEY=V1,V2,...``: the key and its values as given."""

    key: str
    texts: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Cell:
    """One combination of the axes' values and the protocol it runs on."""

    id: str
    values: tuple[tuple[str, str], ...]  # (key, value text), one per axis, in the axes' order
    source: ProtocolSource
    derived: tuple[str, ...] = ()  # the KEY=VALUE overrides a derived key resolved to

    def value(self, key: str) -> str:
        """This cell's value of axis ``key``."""
        return dict(self.values)[key]


def split_values(text: str) -> list[str]:
    """``V1,V2,...`` split at the commas outside brackets and quotes (``[32,32],[64,64]`` is two values)."""
    values, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            values.append(text[start:i].strip())
            start = i + 1
    values.append(text[start:].strip())
    return values


def parse_grid(items: Sequence[str]) -> tuple[GridAxis, ...]:
    """The ``--grid`` items as axes.

    Raises:
        ProtocolError: no item, an item that is not ``KEY=V1,V2,...``, an empty or repeated value, a key
        given twice, a value that cannot name a folder.
    """
    if not items:
        raise ProtocolError("--grid: give at least one KEY=V1,V2,... (e.g. learning.ppo.log_std_init=-1,0)")
    axes: list[GridAxis] = []
    for item in items:
        key, sep, rest = item.partition("=")
        key = key.strip()
        if not sep or not key or not rest.strip():
            raise ProtocolError(
                f"--grid {shown(item)}: expected KEY=V1,V2,... (e.g. regime.human_share=0.3,0.5)"
            )
        texts = split_values(rest)
        if any(not t for t in texts):
            raise ProtocolError(f"--grid {shown(item)}: an empty value")
        if len(set(texts)) != len(texts):
            raise ProtocolError(f"--grid {shown(item)}: a value is listed twice")
        bad = [t for t in texts if _UNSAFE & set(t)]
        if bad:
            raise ProtocolError(
                f"--grid {key}={shown(bad[0])}: no / \\, quotes or control characters in a value (it names a "
                "folder)"
            )
        commented = [t for t in texts if re.search(r"(^|\s)#", t)]
        if commented:
            raise ProtocolError(
                f"--grid {key}={shown(commented[0])}: holds a YAML comment ('#'); give the value alone (it "
                "names a folder)"
            )
        if key in (a.key for a in axes):
            raise ProtocolError(f"--grid {key}: given more than once")
        axes.append(GridAxis(key, tuple(texts)))
    return tuple(axes)


def cell_id(values: Sequence[tuple[str, str]]) -> str:
    """The cell's name and folder: ``key=value`` per axis, joined by ``,``."""
    return ",".join(f"{k}={v}" for k, v in values)


def human_share_overrides(protocol: Protocol, text: str, tasks: Sequence[int]) -> tuple[str, ...]:
    """The overrides that give ``protocol`` the human share ``text`` in ``tasks``: each task's
    ``z_offset_m`` and, where it must follow, ``controller.max_position_error_m``."""
    value = parse_yaml(text, f"--grid {HUMAN_SHARE}={text}")
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ProtocolError(f"--grid {HUMAN_SHARE}={text}: the share must be a finite number > 0")
    shaped = apply_human_share(protocol, float(value), tasks)
    sets = [f"tasks.task{t}.z_offset_m={shaped.tasks.get(t).z_offset_m!r}" for t in tasks]
    bound = shaped.controller.max_position_error_m
    if bound != protocol.controller.max_position_error_m:
        sets.append(f"controller.max_position_error_m={bound!r}")
    return tuple(sets)


def used_digest(protocol: Protocol, tasks: Sequence[int]) -> str:
    """SHA-256 of what a comparison of ``tasks`` reads: the protocol without its :data:`NAMING_FIELDS` and
    the other tasks' references, blocks and baseline lengths."""
    data = json.loads(protocol.model_dump_json())
    for naming in NAMING_FIELDS:
        data.pop(naming, None)
    for name in list(data.get("tasks", {})):
        if name.startswith("task") and name[4:].isdigit() and int(name[4:]) not in tasks:
            del data["tasks"][name]
    study = data.get("study") or {}
    if "blocks" in study:
        study["blocks"] = [b for b in study["blocks"] if b.get("task") in tasks]
    episodes = data.get("learning", {}).get("baseline", {}).get("episodes", {})
    for task in list(episodes):
        if int(task) not in tasks:
            del episodes[task]
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def plan_cells(base: ProtocolSource, axes: Sequence[GridAxis], tasks: Sequence[int]) -> list[Cell]:
    """Every cell of the grid with its validated protocol.

    Raises:
        ProtocolError: a key that is not a protocol field (with the nearest one), a value the schema
        refuses, a key the sweep's ``--set`` already sets, an axis whose values change nothing the
        ``tasks`` use.
    """
    fixed = {o.key for o in base.overrides}
    for axis in axes:
        if axis.key in fixed:
            raise ProtocolError(f"--grid {axis.key}: also set with --set; give it in one of the two")
    cells = []
    for combo in itertools.product(*([(a.key, t) for t in a.texts] for a in axes)):
        name = cell_id(combo)
        if len(name.encode()) > MAX_CELL_NAME_BYTES:
            raise ProtocolError(
                f"--grid: the cell {shown(name)} names a folder of {len(name.encode())} bytes, over the "
                f"{MAX_CELL_NAME_BYTES} a file system allows; use shorter values"
            )
        grid = [parse_override(f"{k}={v}", "--grid") for k, v in combo if k not in DERIVED_KEYS]
        sets = [*base.overrides, *grid]
        source = ProtocolSource.of(base.path, sets)
        protocol = source.load()
        derived: tuple[str, ...] = ()
        for key, text in combo:
            if key == HUMAN_SHARE:
                derived = human_share_overrides(protocol, text, tasks)
                source = ProtocolSource.of(base.path, [*sets, *derived])
                source.load()
        cells.append(Cell(cell_id(combo), tuple(combo), source, derived))
    _check_each_axis_matters(cells, axes, tasks)
    return cells


def _check_each_axis_matters(cells: Sequence[Cell], axes: Sequence[GridAxis], tasks: Sequence[int]) -> None:
    """Refuse an axis along which every cell runs the same comparison (a field the tasks do not use)."""
    digests = {
        c.id: (used_digest(c.source.load(), tasks), c.source.personas().model_dump_json()) for c in cells
    }
    for axis in (a for a in axes if len(a.texts) > 1):
        groups: dict[tuple, set[str]] = {}
        for c in cells:
            rest = tuple(v for v in c.values if v[0] != axis.key)
            groups.setdefault(rest, set()).add(digests[c.id])
        if all(len(found) == 1 for found in groups.values()):
            listed = ", ".join(str(t) for t in tasks)
            raise ProtocolError(
                f"--grid {axis.key}: its values change nothing task(s) {listed} use; grid a field they read"
            )
