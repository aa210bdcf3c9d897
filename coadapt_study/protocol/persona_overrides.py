"""``--set personas.NAME.SECTION.FIELD=VALUE``: change one synthetic participant's parameter for one run.

The synthetic participant's numbers live in the persona file (``protocols/personas.yaml``), not in the
protocol, so a protocol override cannot reach them. A ``--set`` (or ``--grid``) key that starts with
``personas.`` is therefore a dotted path into the persona file from its root: ``personas.average.learning.
prior_guess_mean_n`` is the ``prior_guess_mean_n`` of the ``average`` persona's ``learning`` section, and
the persona name ``all`` writes the field into every persona (``personas.all.learning.prior_guess_mean_n=0``:
every synthetic participant starts from no press). The edited file is validated by the persona schema, so
an override is exactly the persona file with that field edited; the per-participant jitter then applies to
the new value as it applies to the file's.

Such an override belongs to the run's :class:`~coadapt_study.protocol.source.ProtocolSource` like any
``--set``: it is in the manifest's ``sets`` and in the protocol hash, so a resumed run refuses a different
persona override as it refuses a different protocol override.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.overrides import Override, apply_overrides

#: The first segment of a ``--set`` key that edits the persona file instead of the protocol.
PERSONAS_KEY = "personas"
#: The persona name that stands for every persona of the file.
ALL_PERSONAS = "all"


def is_persona_override(o: Override) -> bool:
    """Whether ``o`` edits the persona file (its key starts with ``personas.``)."""
    return o.parts[0] == PERSONAS_KEY


def apply_persona_overrides(data: Any, overrides: Sequence[Override], where: str) -> Any:
    """A copy of the parsed persona file ``data`` with each override written in (``all`` expanded into
    every persona, in file order).

    Raises:
        ProtocolError: an override that is not ``personas.NAME.FIELD...``, names a persona the file does
            not have, or uses ``all`` in a file that has a persona called ``all``; the message names the
            override and ``where`` (the persona file).
    """
    if not overrides:
        return data
    personas = data.get(PERSONAS_KEY) if isinstance(data, dict) else None
    names = list(personas) if isinstance(personas, dict) else []
    expanded: list[Override] = []
    for o in overrides:
        parts = o.parts
        if len(parts) < 3:
            raise ProtocolError(
                f"{o.label}: expected personas.NAME.SECTION.FIELD (NAME a persona of {where} or "
                f"{ALL_PERSONAS!r}), e.g. personas.all.learning.prior_guess_mean_n=20"
            )
        name, rest = parts[1], ".".join(parts[2:])
        if name == ALL_PERSONAS:
            if ALL_PERSONAS in names:
                raise ProtocolError(f"{o.label}: {where} has a persona called {ALL_PERSONAS!r}; name it")
            expanded += [Override(f"{PERSONAS_KEY}.{n}.{rest}", o.text, o.value, o.option) for n in names]
        elif name in names:
            expanded.append(o)
        else:
            raise ProtocolError(
                f"{o.label}: {where} has no persona {name!r}; valid: {', '.join(sorted(names))}, "
                f"or {ALL_PERSONAS!r} for every persona"
            )
    return apply_overrides(data, expanded)
