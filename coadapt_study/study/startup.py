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
    (their solutions cached in it, for the session to use)."""

    protocol: Protocol
    loop: ControlLoop


def check_protocol(source: ProtocolSource) -> CheckedProtocol:
    """Load ``source`` and check that a session can start with it; ProtocolError (one line per error,
    naming the file or override and the field) otherwise."""
    protocol = source.load()
    loop = ControlLoop(protocol)
    for task in (1, 2, 3):
        try:
            loop.start_posture(task)
        except SimulationDivergedError as exc:
            xy = list(protocol.tasks.get(task).start_xy_m)
            raise ProtocolError(
                f"{source.describe()}: tasks.task{task}.start_xy_m: the arm cannot place the tool at the "
                f"start {xy} m on the surface ({exc})"
            ) from None
    return CheckedProtocol(protocol, loop)
