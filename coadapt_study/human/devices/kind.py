"""What a device module declares beside its device class: its ``--device`` kind (:class:`DeviceKind`).

Each device kind module of this package ends with ``KIND = DeviceKind(...)``: the spec's grammar, the
texts people read (``--help``, ``coadapt devices --kinds``, the docs site's device page) and the factory
that builds the device from the protocol's ``human.device`` section.
:mod:`coadapt_study.human.device_registry` collects them, so adding a device is its module and nothing in
a table elsewhere.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import HumanDevice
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


def required_tick(tick_s: float | None) -> float:
    """The agent tick of a kind that needs one (``make_device`` refuses a missing one first)."""
    if tick_s is None:
        raise DeviceError("this device needs tick_s (the agent tick period in s)")
    return tick_s
