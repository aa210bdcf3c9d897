"""The synthetic participant as a device (``synthetic[:PERSONA[:SEED]]``): a persona of
``protocols/personas.yaml``, seeded; the model itself is :mod:`coadapt_study.human.synthetic`."""

from __future__ import annotations

from coadapt_study.human.devices.base import HumanDevice
from coadapt_study.human.devices.kind import Argument, DeviceKind
from coadapt_study.protocol.human import DeviceConfig


def make_persona_device(arg: str, cfg: DeviceConfig, tick_s: float | None) -> HumanDevice:
    """The device of ``synthetic[:PERSONA[:SEED]]`` (``arg`` is the part after ``synthetic:``)."""
    # imports the synthetic participant and the persona model only when one is built: the CLI's
    # --help, which shows every kind, stays fast
    from coadapt_study.human.synthetic import make_synthetic_device

    return make_synthetic_device(arg, cfg, tick_s)


#: this module's ``--device`` kind (collected by :mod:`coadapt_study.human.device_registry`)
KIND = DeviceKind(
    name="synthetic",
    grammar="synthetic[:PERSONA[:SEED]]",
    argument=Argument.OPTIONAL,
    description="the synthetic participant: a persona of `protocols/personas.yaml` "
    "(default: its `default`), seed 0",
    needs="nothing outside the process; as fast as the CPU allows",
    needs_tick=True,
    factory=make_persona_device,
)
