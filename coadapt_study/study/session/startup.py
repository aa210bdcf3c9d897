"""The protocol checks a session makes at start-up, before anything is recorded, and `protocol check` makes.

:func:`check_protocol` is the one definition of "a protocol a study can run with": the file read within
its size limit and parsed strictly, the overrides applied, the schema's validation (types, bounds,
required fields, paths inside the protocol's folder, episode cost), and then the physics: the tool's
start point of every task must be reachable by the arm (the inverse kinematics of the start pose
converges), which no schema can say. ``coadapt run`` and ``coadapt protocol check`` both call it, so
they accept exactly the same files.
"""

from __future__ import annotations

from dataclasses import dataclass

from coadapt_study.errors import ProtocolError, SimulationDivergedError
from coadapt_study.loop import ControlLoop
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource


@dataclass(frozen=True, slots=True)
class CheckedProtocol:
    """A protocol that passed :func:`check_protocol`, with the control loop its start poses were solved on
    (their solutions cached in it, for the session to use), or None when the same physics passed before
    in this process (the session builds its loop when it needs it)."""

    protocol: Protocol
    loop: ControlLoop | None


def check_protocol(source: ProtocolSource) -> CheckedProtocol:
    """Load ``source`` and check that a session can start with it; ProtocolError (one line per error,
    naming the file or override and the field) otherwise."""
    protocol = source.load()
    physics = protocol.model_dump_json(include={"robot", "scene", "controller", "tasks"})
    loop = None
    if physics not in _REACHABLE:
        loop = ControlLoop(protocol)
        for task in (1, 2, 3):
            try:
                loop.start_posture(task)
            except SimulationDivergedError as exc:
                xy = list(protocol.tasks.get(task).start_xy_m)
                raise ProtocolError(
                    f"{source.describe()}: tasks.task{task}.start_xy_m: the arm cannot place the tool at "
                    f"the start {xy} m on the surface ({exc})"
                ) from None
        _REACHABLE.add(physics)
        if len(_REACHABLE) > 64:
            _REACHABLE.pop()
    return CheckedProtocol(protocol, loop)


#: The physics sections (robot, scene, controller, tasks; as JSON) whose start poses were solved in this
#: process: the inverse kinematics is deterministic, so the verdict is kept (a few kB each).
_REACHABLE: set[str] = set()
