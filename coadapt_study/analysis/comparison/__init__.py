"""Statistics, figures and plain-words reports of arm comparisons (``coadapt compare``, ``coadapt sweep``).

The API, each taking a ``comparison.csv`` (or ``sweep.csv``) table and the episode cap of each arm:

* :func:`comparison_stats` -> the ``comparison_stats.csv`` table, per endpoint (:mod:`.arm_stats`);
* :func:`km_figure` -> ``km_taskT_<endpoint>.png`` / ``.pdf`` (:mod:`.km_curves`);
* :func:`comparison_markdown` -> the text of ``comparison.md`` (:mod:`.report`);
* :func:`ratio_to_reference` -> per sweep cell, each arm's KM median over the reference's (:mod:`.ratio`),
  drawn by :func:`ratio_heatmap`, :func:`ratio_lineplot` and :func:`sweep_figures` (:mod:`.ratio_figures`).

Imported lazily, so that importing one submodule (e.g. :mod:`.runs` to check a table) does not load
lifelines and matplotlib.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_HOMES = {
    "comparison_stats": "arm_stats",
    "COMPARISON_STATS_COLUMNS": "arm_stats",
    "km_figure": "km_curves",
    "comparison_markdown": "report",
    "ratio_to_reference": "ratio",
    "RATIO_COLUMNS": "ratio",
    "ratio_heatmap": "ratio_figures",
    "ratio_lineplot": "ratio_figures",
    "sweep_figures": "ratio_figures",
    "COMPARISON_COLUMNS": "runs",
    "arm_runs": "runs",
}
__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        return getattr(import_module(f"{__name__}.{_HOMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
