"""The fake clock of the human-side tests (``pygame_events`` and ``virtual_pad`` are in tests/conftest.py)."""

from __future__ import annotations

import pytest

from coadapt_study.testing.doubles import FakeClock


@pytest.fixture
def clock() -> FakeClock:
    """A hand-driven clock starting at 100 s."""
    return FakeClock(100.0)
