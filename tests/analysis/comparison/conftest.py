"""A builder of small ``comparison.csv`` tables for the comparison tests."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import pandas as pd
import pytest

#: An arm's runs: one episodes_to_success per unit (None: never succeeded).
Arms = Mapping[str, Sequence[int | None]]


def build_frame(arms: Arms, task: int = 1, conditions: Sequence[str] | None = None) -> pd.DataFrame:
    """Units U01.. in every arm (paired), ``episodes_run`` left empty, ``success`` from the episodes."""
    rows = []
    for arm, values in arms.items():
        for i, value in enumerate(values):
            rows.append({
                "arm": arm, "task": task, "unit": f"U{i + 1:02d}", "seed": i,
                "condition": conditions[i] if conditions and arm != "ppo_only" else "",
                "episodes_to_success": value, "success": value is not None, "episodes_run": None,
            })  # fmt: skip
    frame = pd.DataFrame(rows)
    frame["episodes_to_success"] = frame["episodes_to_success"].astype("Int64")
    return frame


@pytest.fixture
def frame_of() -> Callable[..., pd.DataFrame]:
    """:func:`build_frame`."""
    return build_frame
