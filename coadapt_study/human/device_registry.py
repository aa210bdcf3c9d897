"""The ``--device`` grammar: the device kinds collected from :mod:`coadapt_study.human.devices`, the parser
built on them, and their texts for people.

Each device kind module of that package declares its :class:`~coadapt_study.human.devices.kind.DeviceKind`
as ``KIND`` beside its device class; :func:`collect_kinds` imports every module of the package that is not
one of its ``SHARED_MODULES`` (pkgutil, in name order) and takes its ``KIND``. Every place that names a
device spec reads the result, :data:`DEVICE_KINDS`: :func:`make_device` (the only parser), its error
message (the valid specs), the ``--help`` of every command taking ``--device`` (:func:`device_option_help`),
``coadapt devices --kinds`` (:func:`device_table_text`) and the docs site's device page
(:func:`device_table_markdown`). Adding a device is its module in that package.

A spec is the kind's name, then ``:`` and its argument when it takes one (``scripted:PATH.csv``,
``synthetic:average:7``). Names are matched case-insensitively, the longest first, so
``synthetic:cohort:3:0`` is a cohort draw and ``synthetic:cohort`` alone is an error, not a persona.
"""

from __future__ import annotations

import importlib
import pkgutil
from types import ModuleType

from coadapt_study.errors import DeviceError
from coadapt_study.human import devices
from coadapt_study.human.devices.base import HumanDevice
from coadapt_study.human.devices.kind import Argument, DeviceKind
from coadapt_study.protocol.human import DeviceConfig


def kind_modules(package: ModuleType = devices) -> list[ModuleType]:
    """Every module of ``package`` that is a device kind (not one of its ``SHARED_MODULES``), by name."""
    names = sorted(info.name for info in pkgutil.iter_modules(package.__path__))
    shared: frozenset[str] = getattr(package, "SHARED_MODULES", frozenset())
    return [importlib.import_module(f"{package.__name__}.{name}") for name in names if name not in shared]


def collect_kinds(package: ModuleType = devices) -> tuple[DeviceKind, ...]:
    """The ``KIND`` of every device kind module of ``package``, ordered by the kind's name.

    Raises:
        DeviceError: a kind module declares no ``KIND`` (a :class:`DeviceKind`), or two declare one name.
    """
    kinds: dict[str, DeviceKind] = {}
    for module in kind_modules(package):
        kind = getattr(module, "KIND", None)
        if not isinstance(kind, DeviceKind):
            raise DeviceError(
                f"{module.__name__} declares no KIND (a DeviceKind) and is not one of SHARED_MODULES"
            )
        if kind.name in kinds:
            raise DeviceError(f"{module.__name__}: device kind {kind.name!r} is declared twice")
        kinds[kind.name] = kind
    return tuple(kinds[name] for name in sorted(kinds))


#: Every ``--device`` kind, from the device modules of :mod:`coadapt_study.human.devices`.
DEVICE_KINDS: tuple[DeviceKind, ...] = collect_kinds()

__all__ = [
    "DEVICE_KINDS",
    "collect_kinds",
    "device_option_help",
    "device_table_markdown",
    "device_table_text",
    "kind_modules",
    "make_device",
    "open_device",
    "parse_spec",
    "valid_specs",
]


def valid_specs() -> str:
    """The valid specs, comma-separated, for error messages."""
    return ", ".join(kind.grammar for kind in DEVICE_KINDS)


def device_option_help() -> str:
    """The ``--device`` option's help text: every spec, then where the table is."""
    return " | ".join(kind.grammar for kind in DEVICE_KINDS) + " (what each needs: coadapt devices --kinds)"


def device_table_markdown() -> str:
    """The device kinds as a Markdown table (the docs site's device page holds this text)."""
    rows = ["| `--device` | what it is | what it needs |", "|---|---|---|"]
    rows += [f"| `{kind.grammar}` | {kind.description} | {kind.needs} |" for kind in DEVICE_KINDS]
    return "\n".join(rows)


def device_table_text() -> list[str]:
    """The device kinds as plain lines for a terminal (``coadapt devices --kinds``)."""
    width = max(len(kind.grammar) for kind in DEVICE_KINDS)
    lines: list[str] = []
    for kind in DEVICE_KINDS:
        lines.append(f"{kind.grammar:<{width}}  {kind.description.replace('`', '')}")
        lines.append(f"{'':<{width}}  needs: {kind.needs.replace('`', '')}")
    return lines


def parse_spec(spec: str) -> tuple[DeviceKind, str]:
    """The kind of ``spec`` and its argument ("" when none).

    Raises:
        DeviceError: no kind has that name, or the argument is missing or not expected (the message
            lists the valid specs).
    """
    parts = spec.split(":")
    heads = [part.strip().lower() for part in parts]
    for kind in sorted(DEVICE_KINDS, key=lambda k: -k.name.count(":")):
        words = kind.name.split(":")
        if heads[: len(words)] != words:
            continue
        argument = ":".join(parts[len(words) :])
        if kind.argument == Argument.NONE and argument:
            raise DeviceError(f"device {spec!r}: {kind.name} takes no argument; valid: {valid_specs()}")
        if kind.argument == Argument.REQUIRED and not argument.strip():
            raise DeviceError(f"device {spec!r}: expected {kind.grammar}; valid: {valid_specs()}")
        return kind, argument
    raise DeviceError(f"unknown device {spec!r}; valid: {valid_specs()}")


def make_device(spec: str, cfg: DeviceConfig, *, tick_s: float | None = None) -> HumanDevice:
    """The (not yet opened) device for ``spec`` (one of :data:`DEVICE_KINDS`).

    Args:
        spec: e.g. ``ps4``, ``scripted:PATH.csv``, ``synthetic:average:7``.
        cfg: the protocol's ``human.device`` section.
        tick_s: agent tick period in s; required by the kinds whose time advances one tick per read.

    Raises:
        DeviceError: unknown or malformed spec (the message lists the valid ones), missing ``tick_s``,
            or the kind's own refusal (unknown persona, bad seed, unreadable script).
    """
    kind, argument = parse_spec(spec)
    if kind.needs_tick and tick_s is None:
        raise DeviceError(f"device {spec!r} needs tick_s (the agent tick period in s)")
    return kind.factory(argument, cfg, tick_s)


def open_device(spec: str, cfg: DeviceConfig, *, tick_s: float | None = None) -> HumanDevice:
    """:func:`make_device` and :meth:`HumanDevice.open`; use the result as a context manager to close it."""
    return make_device(spec, cfg, tick_s=tick_s).open()
