"""A tiny protocol for simulated cohorts: 1 s episodes, a few episodes per block, short baselines."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from coadapt_study.testing.protocols import write_short_protocol


def write_tiny_protocol(folder: Path) -> Path:
    """Short episodes and limits, one baseline seed of 4 episodes, small retraining plans."""
    p = write_short_protocol(folder, episodes=(3, 3, 2))
    d = yaml.safe_load(p.read_text())
    d["learning"]["baseline"]["episodes"] = {1: 4, 2: 4, 3: 4}
    d["learning"]["baseline"]["seeds"] = [0]
    d["learning"]["evaluation"]["test_every_episodes"] = 2
    d["study"]["retrain"] = [
        {"task": 2, "episodes": 3, "select": "worst_failed"},
        {"task": 3, "episodes": 2, "select": "all"},
    ]
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return p


@pytest.fixture()
def tiny_protocol(tmp_path: Path) -> Path:
    return write_tiny_protocol(tmp_path / "protocols")
