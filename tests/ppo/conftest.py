"""Fixtures of the PPO tests."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager

import pytest

from coadapt_study.errors import SimulationDivergedError
from coadapt_study.loop.control_loop import ControlLoop


@pytest.fixture
def diverging_at() -> Callable[[int], AbstractContextManager[None]]:
    """``with diverging_at(k):`` the simulation diverges at the k-th agent tick from the block's start
    (``ControlLoop.substeps`` raises SimulationDivergedError at its k-th call; the others run)."""

    @contextmanager
    def at(tick: int) -> Iterator[None]:
        original = ControlLoop.substeps
        calls = {"n": 0}

        def diverging(self, n, stats=None):
            calls["n"] += 1
            if calls["n"] == tick:
                raise SimulationDivergedError("forced by the test")
            return original(self, n, stats)

        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(ControlLoop, "substeps", diverging)
            yield

    return at


def changed(model, dotted: str, value):
    """A copy of the pydantic ``model`` with the field at the dotted path set to ``value`` (not validated)."""
    head, _, rest = dotted.partition(".")
    if not rest:
        return model.model_copy(update={head: value})
    return model.model_copy(update={head: changed(getattr(model, head), rest, value)})
