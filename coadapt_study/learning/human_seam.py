"""The env's human seam: where a participant's (or a model's, or a script's) force enters.

The env calls :meth:`HumanForceSource.after_step` at the end of every agent tick with that tick's
``info``; the force it returns (a press in N, 0-100) is applied at the *next* tick: the unit delay
``z^-1`` of the paper's Fig. 1. At an episode start the delayed force is 0 N.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class HumanForceSource(Protocol):
    """Anything that supplies the human's z press force, one value per agent tick."""

    def reset(self) -> None:
        """Called at every episode start."""

    def after_step(self, info: Mapping[str, Any]) -> float:
        """The press force (N, >= 0) to apply at the next tick, given this tick's info."""


class ScriptedForce:
    """A force as a function of the simulated time of the next tick: ``fn(t_s) -> N``."""

    def __init__(self, fn: Callable[[float], float]) -> None:
        self.fn = fn
        self.calls = 0

    def reset(self) -> None:
        """Nothing to forget."""
        self.calls = 0

    def after_step(self, info: Mapping[str, Any]) -> float:
        """``fn`` at the time the next tick starts."""
        self.calls += 1
        return float(self.fn(float(info["t_s"])))
