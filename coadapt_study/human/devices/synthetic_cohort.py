"""A participant of a sampled synthetic cohort as a device (``synthetic:cohort:SEED:INDEX``), drawn as
``coadapt simulate`` draws it; the draw itself is :mod:`coadapt_study.human.cohort_device`."""

from __future__ import annotations

from coadapt_study.human.devices.base import HumanDevice
from coadapt_study.human.devices.kind import Argument, DeviceKind
from coadapt_study.protocol.human import DeviceConfig


def make_cohort_member(arg: str, cfg: DeviceConfig, tick_s: float | None) -> HumanDevice:
    """The device of ``synthetic:cohort:SEED:INDEX`` (``arg`` is ``SEED:INDEX``)."""
    # imports the synthetic participant and the persona model only when one is built: --help stays fast
    from coadapt_study.human.cohort_device import make_cohort_device

    return make_cohort_device(arg, cfg, tick_s)


#: this module's ``--device`` kind (collected by :mod:`coadapt_study.human.device_registry`)
KIND = DeviceKind(
    name="synthetic:cohort",
    grammar="synthetic:cohort:SEED:INDEX",
    argument=Argument.REQUIRED,
    description="participant INDEX (from 0) of the synthetic cohort sampled with SEED, "
    "as `coadapt simulate` draws it",
    needs="nothing outside the process; as fast as the CPU allows",
    needs_tick=True,
    factory=make_cohort_member,
)
