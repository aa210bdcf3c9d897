"""Input devices of the human agent and the factory that opens one from a short spec string.

Specs: ``ps4`` (DualShock 4 via pygame/SDL), ``keyboard``, ``scripted:PATH.csv`` (needs ``tick_s``),
``synthetic[:PERSONA[:SEED]]`` (the synthetic participant; needs ``tick_s``).
"""

from __future__ import annotations

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.base import HumanCommand, HumanDevice
from coadapt_study.human.devices.dualshock import DualShockDevice, PadInfo, list_pads
from coadapt_study.human.devices.keyboard import KeyboardDevice
from coadapt_study.human.devices.scripted import ScriptedDevice, load_force_script
from coadapt_study.protocol.human import DeviceConfig

#: Device specs understood by :func:`open_device` (``scripted`` takes ``:PATH.csv``).
DEVICE_SPECS = ("ps4", "keyboard", "scripted:PATH.csv", "synthetic[:PERSONA]")

__all__ = [
    "DEVICE_SPECS",
    "DualShockDevice",
    "HumanCommand",
    "HumanDevice",
    "KeyboardDevice",
    "PadInfo",
    "ScriptedDevice",
    "list_pads",
    "load_force_script",
    "make_device",
    "open_device",
]


def make_device(spec: str, cfg: DeviceConfig, *, tick_s: float | None = None) -> HumanDevice:
    """The (not yet opened) device for ``spec``.

    Args:
        spec: ``ps4``, ``keyboard``, ``scripted:PATH.csv`` or ``synthetic[:PERSONA[:SEED]]``.
        cfg: the protocol's ``human.device`` section.
        tick_s: agent tick period in s; required by ``scripted`` and ``synthetic`` (their time advances
            one tick per read).

    Raises:
        DeviceError: unknown spec (the message lists the valid ones) or missing ``tick_s``.
    """
    kind, _, arg = spec.partition(":")
    kind = kind.strip().lower()
    if kind == "ps4" and not arg:
        return DualShockDevice(cfg.dualshock, cfg.force_max_n)
    if kind == "keyboard" and not arg:
        return KeyboardDevice(cfg.keyboard, cfg.force_max_n)
    if kind == "scripted" and arg:
        if tick_s is None:
            raise DeviceError(f"device {spec!r} needs tick_s (the agent tick period in s)")
        return ScriptedDevice(arg, cfg.force_max_n, tick_s)
    if kind == "synthetic" and arg.startswith("cohort:"):
        from coadapt_study.human.cohort_device import make_cohort_device

        return make_cohort_device(arg, cfg, tick_s)
    if kind == "synthetic":
        from coadapt_study.human.synthetic import make_synthetic_device

        return make_synthetic_device(arg, cfg, tick_s)
    raise DeviceError(f"unknown device {spec!r}; valid: {', '.join(DEVICE_SPECS)}")


def open_device(spec: str, cfg: DeviceConfig, *, tick_s: float | None = None) -> HumanDevice:
    """:func:`make_device` and :meth:`HumanDevice.open`; use the result as a context manager to close it."""
    return make_device(spec, cfg, tick_s=tick_s).open()
