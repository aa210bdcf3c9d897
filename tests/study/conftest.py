"""A shortened protocol for session tests: 1 s episodes, 2-3 episodes per block
(:func:`coadapt_study.testing.protocols.write_short_protocol`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from coadapt_study.testing.protocols import write_short_protocol


@pytest.fixture()
def short_protocol(tmp_path: Path) -> Path:
    return write_short_protocol(tmp_path / "protocols")
