"""A recorded synthetic session (Tasks 1 and 2, short episodes) shared by the export tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from coadapt_study.cli.app import main
from coadapt_study.testing.protocols import write_short_protocol


def record_synthetic_session(root: Path) -> Path:
    """``root/participants/`` holding P01's whole synthetic session (3 + 2 human episodes of 1 s, 2 tests)."""
    protocol = write_short_protocol(root / "protocols")
    data = root / "participants"
    args = [
        "run",
        "--participant",
        "P01",
        "--device",
        "synthetic",
        "--data",
        str(data),
        "--protocol",
        str(protocol),
    ]
    assert main(args) == 0
    return data


@pytest.fixture(scope="package")
def recorded(tmp_path_factory) -> Path:
    """A recorded synthetic session's data folder (:func:`record_synthetic_session`)."""
    return record_synthetic_session(tmp_path_factory.mktemp("recorded"))


@pytest.fixture
def minari_root(tmp_path, monkeypatch) -> Path:
    """Where a test exports to; Minari reads datasets from there (and nowhere else) during the test."""
    out = tmp_path / "datasets"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(out))
    return out
