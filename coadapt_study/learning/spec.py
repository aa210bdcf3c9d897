"""A gymnasium :class:`~gymnasium.envs.registration.EnvSpec` that rebuilds a recorded session's env.

A dataset exported from recorded sessions (``coadapt export --format minari``) carries an EnvSpec whose
keyword arguments are JSON: the task and the protocol as the session's manifest holds it
(``Protocol.model_dump(mode="json")``). :func:`make_recorded_env`, the spec's entry point, validates that
dump back into a :class:`~coadapt_study.protocol.schema.Protocol` and builds
:class:`~coadapt_study.learning.env.CoAdaptEnv` with it, so ``gym.make(spec)`` (and Minari's
``recover_environment``) gives the env the data was recorded in.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from gymnasium.envs.registration import EnvSpec

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.registration import ENV_IDS
from coadapt_study.protocol.loader import protocol_from_mapping
from coadapt_study.protocol.schema import Protocol

#: The entry point of :func:`recorded_env_spec`'s specs.
ENTRY_POINT = "coadapt_study.learning.spec:make_recorded_env"


def _integer_keys(value: Any) -> Any:
    """``value`` with every mapping key that JSON turned from an integer into digits made an integer
    again (the protocol's maps keyed by task number)."""
    if isinstance(value, Mapping):
        return {
            (int(k) if isinstance(k, str) and k.isdigit() else k): _integer_keys(v) for k, v in value.items()
        }
    if isinstance(value, list):
        return [_integer_keys(v) for v in value]
    return value


def protocol_from_dump(dump: Mapping[str, Any], source: str = "<recorded protocol>") -> Protocol:
    """The Protocol of a JSON protocol dump (a manifest's ``protocol``); ProtocolError naming ``source``
    and the field when it does not validate."""
    return protocol_from_mapping(_integer_keys(dict(dump)), source=source)


def recorded_env_spec(task: int, protocol_dump: Mapping[str, Any]) -> EnvSpec:
    """The EnvSpec of Task ``task`` under the dumped protocol (JSON-serialisable, as Minari stores it)."""
    return EnvSpec(
        id=ENV_IDS[task],
        entry_point=ENTRY_POINT,
        kwargs={"task": task, "protocol": dict(protocol_dump)},
    )


def make_recorded_env(task: int, protocol: Mapping[str, Any] | None = None, **kwargs: Any) -> CoAdaptEnv:
    """``CoAdaptEnv(task, protocol)`` from a spec's JSON keyword arguments (``protocol``: a dump, or None
    for the schema's defaults, as ``gym.make("coadapt/Task1-v0")`` has); other ``kwargs``
    (``render_mode``) go to the env."""
    return CoAdaptEnv(task, protocol_from_dump(protocol) if protocol is not None else None, **kwargs)
