"""The ``--device`` grammar: one table of device kinds, the parser built on it, and its texts for people.

Every place that names a device spec reads :data:`DEVICE_KINDS`: :func:`make_device` (the only parser),
its error message (the valid specs), the ``--help`` of every command taking ``--device``
(:func:`device_option_help`) and the README's device table (:func:`device_table_markdown`; a test holds
the README to it). Adding a device is one :class:`DeviceKind` row here.

A spec is the kind's name, then ``:`` and its argument when it takes one (``scripted:PATH.csv``,
``synthetic:average:7``). Names are matched case-insensitively, the longest first, so
``synthetic:cohort:3:0`` is a cohort draw and ``synthetic:cohort`` alone is an error, not a persona.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import HumanDevice
from coadapt_study.human.devices.dualshock import DualShockDevice
from coadapt_study.human.devices.keyboard import KeyboardDevice
from coadapt_study.human.devices.scripted import ScriptedDevice
from coadapt_study.human.devices.web import WebDevice
from coadapt_study.protocol.human import DeviceConfig

#: ``factory(argument, cfg, tick_s)``: the (not yet opened) device; ``argument`` is the text after the
#: kind's name and its ``:`` ("" when there is none); ``tick_s`` is None only for kinds not needing it.
DeviceFactory = Callable[[str, DeviceConfig, float | None], HumanDevice]


class Argument(StrEnum):
    """Whether a kind's name is followed by ``:ARGUMENT``."""

    NONE = "none"
    OPTIONAL = "optional"
    REQUIRED = "required"


@dataclass(frozen=True, slots=True)
class DeviceKind:
    """One kind of ``--device`` spec.

    Attributes:
        name: the spec's head, one or more ``:``-separated words (``synthetic:cohort``), lower case.
        grammar: the whole spec as users write it, with its argument in capitals (``scripted:PATH.csv``).
        argument: whether ``:ARGUMENT`` follows the name.
        description: one line: what the device is.
        needs: one line: what it needs to run (hardware, a file, the agent tick).
        needs_tick: its time advances one agent tick per read, so the factory needs ``tick_s``.
        factory: builds the device from the argument (see :data:`DeviceFactory`).
    """

    name: str
    grammar: str
    argument: Argument
    description: str
    needs: str
    needs_tick: bool
    factory: DeviceFactory


DEVICE_KINDS: tuple[DeviceKind, ...] = (
    DeviceKind(
        name="ps4",
        grammar="ps4",
        argument=Argument.NONE,
        description="a DualShock 4 pad (pygame/SDL): the right stick presses, the pad rumbles",
        needs="the pad over USB or Bluetooth (`coadapt devices` lists what SDL sees)",
        needs_tick=False,
        factory=lambda _arg, cfg, _tick: DualShockDevice(cfg.dualshock, cfg.force_max_n),
    ),
    DeviceKind(
        name="keyboard",
        grammar="keyboard",
        argument=Argument.NONE,
        description="the keyboard: hold up/down to ramp the press force; keys for confirm, end early, pause",
        needs="the participant window (keys arrive through it); no rumble",
        needs_tick=False,
        factory=lambda _arg, cfg, _tick: KeyboardDevice(cfg.keyboard, cfg.force_max_n),
    ),
    DeviceKind(
        name="web",
        grammar="web",
        argument=Argument.NONE,
        description="the participant's own pad in their browser (Gamepad API; rumble by `playEffect`)",
        needs="`coadapt serve`, which opens it for a participant's link",
        needs_tick=False,
        factory=lambda _arg, cfg, _tick: WebDevice(cfg),
    ),
    DeviceKind(
        name="scripted",
        grammar="scripted:PATH.csv",
        argument=Argument.REQUIRED,
        description="press forces replayed from a file (`t_s,force_n` rows, N)",
        needs="the CSV file; advances one agent tick per read",
        needs_tick=True,
        factory=lambda arg, cfg, tick: ScriptedDevice(arg, cfg.force_max_n, _tick(tick)),
    ),
    DeviceKind(
        name="synthetic",
        grammar="synthetic[:PERSONA[:SEED]]",
        argument=Argument.OPTIONAL,
        description="the synthetic participant: a persona of `protocols/personas.yaml` "
        "(default: its `default`), seed 0",
        needs="nothing outside the process; as fast as the CPU allows",
        needs_tick=True,
        factory=lambda arg, cfg, tick: _synthetic(arg, cfg, tick),
    ),
    DeviceKind(
        name="synthetic:cohort",
        grammar="synthetic:cohort:SEED:INDEX",
        argument=Argument.REQUIRED,
        description="participant INDEX (from 0) of the synthetic cohort sampled with SEED, "
        "as `coadapt simulate` draws it",
        needs="nothing outside the process; as fast as the CPU allows",
        needs_tick=True,
        factory=lambda arg, cfg, tick: _cohort(arg, cfg, tick),
    ),
)


def _synthetic(arg: str, cfg: DeviceConfig, tick_s: float | None) -> HumanDevice:
    """``synthetic[:PERSONA[:SEED]]``."""
    # imports the synthetic participant and the persona model: the CLI's --help, which shows
    # this table, stays fast
    from coadapt_study.human.synthetic import make_synthetic_device

    return make_synthetic_device(arg, cfg, tick_s)


def _cohort(arg: str, cfg: DeviceConfig, tick_s: float | None) -> HumanDevice:
    """``synthetic:cohort:SEED:INDEX``."""
    # imports the synthetic participant and the persona model: --help stays fast
    from coadapt_study.human.cohort_device import make_cohort_device

    return make_cohort_device(arg, cfg, tick_s)


def _tick(tick_s: float | None) -> float:
    """The agent tick of a kind that needs one (:func:`make_device` refuses a missing one first)."""
    if tick_s is None:
        raise DeviceError("this device needs tick_s (the agent tick period in s)")
    return tick_s


def valid_specs() -> str:
    """The valid specs, comma-separated, for error messages."""
    return ", ".join(kind.grammar for kind in DEVICE_KINDS)


def device_option_help() -> str:
    """The ``--device`` option's help text: every spec, then where the table is."""
    return " | ".join(kind.grammar for kind in DEVICE_KINDS) + " (what each needs: coadapt devices --kinds)"


def device_table_markdown() -> str:
    """The device kinds as a Markdown table (the README's device table is this text)."""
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
