"""The input devices of a person: the DualShock 4 pad, the keyboard, replayed force scripts.

Which spec opens which device (``--device``) is :mod:`coadapt_study.human.device_registry`; the synthetic
participant is :mod:`coadapt_study.human.synthetic`.
"""

from __future__ import annotations

from coadapt_study.human.devices.base import HumanCommand, HumanDevice
from coadapt_study.human.devices.dualshock import DualShockDevice
from coadapt_study.human.devices.keyboard import KeyboardDevice
from coadapt_study.human.devices.scripted import ScriptedDevice, load_force_script
from coadapt_study.human.devices.sdl_mapping import PadInfo, list_pads

__all__ = [
    "DualShockDevice",
    "HumanCommand",
    "HumanDevice",
    "KeyboardDevice",
    "PadInfo",
    "ScriptedDevice",
    "list_pads",
    "load_force_script",
]
