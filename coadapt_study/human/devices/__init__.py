"""The input devices of a person: one module per ``--device`` kind (the DualShock 4 pad, the keyboard,
the browser's pad, replayed force scripts, the synthetic participant), each declaring its ``KIND`` beside
its device, and the modules they share (:data:`SHARED_MODULES`).

:mod:`coadapt_study.human.device_registry` collects the kinds from this package; the synthetic
participant's model is :mod:`coadapt_study.human.synthetic`.
"""

from __future__ import annotations

from coadapt_study.human.devices.base import HumanCommand, HumanDevice
from coadapt_study.human.devices.dualshock import DualShockDevice
from coadapt_study.human.devices.keyboard import KeyboardDevice
from coadapt_study.human.devices.scripted import ScriptedDevice, load_force_script
from coadapt_study.human.devices.sdl_mapping import PadInfo, list_pads

#: The modules of this package that are not a device kind: what the kinds share (the device base
#: class, the kind record, the SDL pad mapping, the virtual pad for tests). Every other module of the
#: package is one device kind and declares ``KIND``.
SHARED_MODULES: frozenset[str] = frozenset({"base", "kind", "sdl_mapping", "virtual"})

__all__ = [
    "SHARED_MODULES",
    "DualShockDevice",
    "HumanCommand",
    "HumanDevice",
    "KeyboardDevice",
    "PadInfo",
    "ScriptedDevice",
    "list_pads",
    "load_force_script",
]
