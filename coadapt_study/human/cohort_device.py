"""The synthetic participant of a sampled cohort: device spec ``synthetic:cohort:SEED:INDEX``.

``sample_cohort(n, SEED)[INDEX]`` depends only on (SEED, INDEX), so a participant of a simulated study
is re-created exactly, with its persona's per-participant jitter, from the spec recorded in its manifest.
"""

from __future__ import annotations

from coadapt_study.errors import DeviceError
from coadapt_study.human.personas import sample_cohort
from coadapt_study.human.synthetic import SyntheticParticipant
from coadapt_study.protocol.human import DeviceConfig
from coadapt_study.protocol.synthetic import PersonaSet, load_personas
from coadapt_study.seeds import MAX_COHORT


def cohort_spec(cohort_seed: int, index: int) -> str:
    """The device spec of participant ``index`` (0-based) of the cohort sampled with ``cohort_seed``."""
    return f"synthetic:cohort:{cohort_seed}:{index}"


def make_cohort_device(
    arg: str, cfg: DeviceConfig, tick_s: float | None, personas: PersonaSet | None = None
) -> SyntheticParticipant:
    """The device for ``synthetic:cohort:SEED:INDEX`` (``arg`` is ``SEED:INDEX``), drawn from ``personas``
    (the shipped persona file when None; a comparison passes the file with its ``--set personas.…``
    overrides, :meth:`~coadapt_study.protocol.source.ProtocolSource.personas`).

    Raises:
        DeviceError: ``arg`` is not two integers >= 0, INDEX is past the largest cohort
            (:data:`~coadapt_study.seeds.MAX_COHORT`; drawing participant INDEX draws the INDEX before
            it, so an unbounded INDEX would never finish), or ``tick_s`` is missing.
    """
    spec = f"synthetic:cohort:{arg}"
    try:
        seed_text, index_text = arg.split(":")
        seed, index = int(seed_text), int(index_text)
    except ValueError:
        raise DeviceError(f"device {spec!r}: expected synthetic:cohort:SEED:INDEX") from None
    if seed < 0 or index < 0:
        raise DeviceError(f"device {spec!r}: seed and index must be >= 0")
    if index >= MAX_COHORT:
        raise DeviceError(
            f"device {spec!r}: index {index} is past the largest cohort ({MAX_COHORT} participants: "
            f"index 0..{MAX_COHORT - 1})"
        )
    if tick_s is None:
        raise DeviceError(f"device {spec!r} needs tick_s (the agent tick period in s)")
    personas = personas if personas is not None else load_personas()
    draw = sample_cohort(index + 1, seed, personas)[index]
    return SyntheticParticipant(
        draw.params,
        tick_s,
        force_max_n=cfg.force_max_n,
        seed=draw.seed,
        persona=draw.persona,
        questionnaire=personas.questionnaire,
    )
