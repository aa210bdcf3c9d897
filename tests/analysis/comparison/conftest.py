"""A builder of small ``comparison.csv`` tables for the comparison tests."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import pandas as pd
import pytest

#: An arm's runs: one episode of an endpoint per unit (None: not reached).
Arms = Mapping[str, Sequence[int | None]]


def build_frame(
    arms: Arms, task: int = 1, conditions: Sequence[str] | None = None, sustained: Arms | None = None
) -> pd.DataFrame:
    """Units U01.. in every arm (paired), ``episodes_run`` left empty, ``episodes_to_first_success`` from
    ``arms`` and ``success`` from it; ``episodes_to_sustained_success`` from ``sustained`` (no such column
    without it)."""
    rows = []
    for arm, values in arms.items():
        for i, value in enumerate(values):
            rows.append(
                {
                    "arm": arm,
                    "task": task,
                    "unit": f"U{i + 1:02d}",
                    "seed": i,
                    "condition": conditions[i] if conditions and arm != "ppo_only" else "",
                    "episodes_to_first_success": value,
                    "success": value is not None,
                    "episodes_run": None,
                }
            )
            if sustained is not None:
                rows[-1]["episodes_to_sustained_success"] = sustained[arm][i]
    frame = pd.DataFrame(rows)
    columns = [c for c in ("episodes_to_first_success", "episodes_to_sustained_success") if c in frame]
    return frame.astype(dict.fromkeys(columns, "Int64"))


@pytest.fixture
def frame_of() -> Callable[..., pd.DataFrame]:
    """:func:`build_frame`."""
    return build_frame
