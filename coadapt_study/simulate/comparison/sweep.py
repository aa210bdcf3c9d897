"""``coadapt sweep``: where does human guidance help? The comparison of ``coadapt compare`` in every cell
of a grid of protocol settings, on paired units, on local workers or a Ray cluster.

Each cell (:mod:`.sweep_grid`) is a comparison folder ``<out>/cells/<cell>/`` laid out and resumed as
``coadapt compare``'s; every cell's arm runs join one queue, longest first. ``<out>/sweep.json`` records
the grid and the settings: an ``--out`` that holds a sweep of another grid is refused, and a rerun of
the same command resumes (finished arm runs are kept; a run cut short by Ctrl-C or a killed worker is
set aside and run again). Then it writes, into ``<out>``:

- ``sweep.csv``: one row per arm run, the cell (``cell`` and one column per grid key) and the columns of
  ``comparison.csv``;
- ``sweep_stats.csv``: per endpoint (``endpoint`` column: ``episodes_to_first_success`` and
  ``episodes_to_sustained_success``, :mod:`coadapt_study.learning.success`), cell, task and arm, its
  Kaplan-Meier median and the ratio to the reference arm's with a paired bootstrap 95 % CI
  (:func:`coadapt_study.analysis.comparison.ratio_to_reference`);
- ``figures/``: per endpoint, the ratio per cell, a line plot for one grid key and heat maps for two
  (PDF + PNG; the file names start ``sweep_first_`` or ``sweep_sustained_``);
- ``sweep.md``: in plain words, per task and arm, where it beats the reference arm, where it does not, and
  where the data cannot tell.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from coadapt_study.analysis.comparison import ratio_to_reference, sweep_figures
from coadapt_study.analysis.comparison.runs import SWEEP_FILE
from coadapt_study.arms import ARMS, REFERENCE_ARM
from coadapt_study.errors import ProtocolError, SimulationInterruptedError
from coadapt_study.learning.success import ENDPOINT_SLUGS, ENDPOINTS, endpoint_words
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.atomic import atomic_write_text, atomic_write_with
from coadapt_study.recording.folders import output_folder
from coadapt_study.recording.readers import read_json_object
from coadapt_study.recording.records import SWEEP_CELLS_DIR
from coadapt_study.simulate.comparison.compare import SETTINGS_FILE as COMPARISON_SETTINGS
from coadapt_study.simulate.comparison.compare import (
    ArmRunOptions,
    ComparisonOptions,
    check_options,
    claim,
    execute,
    plan,
    protocol_digest,
    settings,
    write_comparison,
)
from coadapt_study.simulate.comparison.run import ArmJob, ArmOutcome
from coadapt_study.simulate.comparison.sweep_grid import Cell, GridAxis, parse_grid, plan_cells
from coadapt_study.simulate.comparison.tables import comparison_frame
from coadapt_study.simulate.jobs import JobResult
from coadapt_study.simulate.progress import EpisodeProgress

SETTINGS_FILE = "sweep.json"
STATS_FILE, WORDS_FILE, FIGURES_DIR = "sweep_stats.csv", "sweep.md", "figures"


@dataclass(frozen=True, kw_only=True)
class SweepOptions(ArmRunOptions):
    """What ``coadapt sweep`` was asked to do: the shared options and the ``--grid`` items."""

    grid: tuple[str, ...]


@dataclass
class SweepResult:
    """The cells, every arm run's outcome by cell, the failed jobs and the files written."""

    out: Path
    cells: list[Cell]
    outcomes: dict[str, list[ArmOutcome]] = field(default_factory=dict)
    failed: list[JobResult] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def prepare(opts: SweepOptions) -> tuple[ProtocolSource, tuple[GridAxis, ...], list[Cell]]:
    """Every check before anything is written: the grid, each cell's protocol and comparison settings."""
    path = None if opts.protocol_path is None else Path(opts.protocol_path).resolve()
    base = ProtocolSource.of(path, opts.sets)
    axes = parse_grid(opts.grid)
    cells = plan_cells(base, axes, opts.tasks)
    for cell in cells:
        check_options(_comparison(opts, cell), cell.source.load(), cell.source.describe())
    return base, axes, cells


def _comparison(opts: SweepOptions, cell: Cell) -> ComparisonOptions:
    """The comparison of one cell."""
    return ComparisonOptions(
        tasks=opts.tasks,
        arms=opts.arms,
        units=opts.units,
        cap=opts.cap,
        cohort_seed=opts.cohort_seed,
        out=Path(opts.out) / SWEEP_CELLS_DIR / cell.id,
        workers=opts.workers,
        ray=opts.ray,
        progress=False,
    )


def sweep_settings(opts: SweepOptions, base: ProtocolSource, axes: tuple[GridAxis, ...]) -> dict:
    """What ``sweep.json`` records: the grid, the settings and the protocol (a rerun must repeat them)."""
    return {
        "grid": [[a.key, list(a.texts)] for a in axes],
        "tasks": list(opts.tasks),
        "arms": list(opts.arms),
        "units": opts.units,
        "cap": opts.cap,
        "cohort_seed": opts.cohort_seed,
        "protocol": str(base.path),
        "sets": base.override_texts,
        "protocol_values_sha256": protocol_digest(base.load()),
    }


def run_sweep(opts: SweepOptions) -> SweepResult:
    """Run (or resume) the sweep and write its files (module docstring)."""
    base, axes, cells = prepare(opts)
    out = Path(opts.out).resolve()
    output_folder(out)
    claim(out / SETTINGS_FILE, sweep_settings(opts, base, axes), what="sweep")
    jobs: dict[str, list[ArmJob]] = {}
    for cell in cells:
        copts = _comparison(opts, cell)
        protocol = cell.source.load()
        cell_out = out / SWEEP_CELLS_DIR / cell.id
        output_folder(cell_out)
        claim(cell_out / COMPARISON_SETTINGS, settings(copts, protocol, cell.source))
        jobs[cell.id] = plan(copts, protocol, cell.source, cell_out, group=cell.id)
    queue = [j for cell_jobs in jobs.values() for j in cell_jobs]
    progress = EpisodeProgress(out, sum(j.episodes for j in queue), enabled=opts.progress)
    try:
        results = execute(queue, opts.workers, opts.ray, progress)
    except KeyboardInterrupt:
        raise SimulationInterruptedError(
            f"interrupted; run the same command again to resume (finished arm runs are kept in {out})"
        ) from None
    finally:
        progress.close()
    ran = {r.name: r for r in results}
    result = SweepResult(out, cells, failed=[r for r in results if not r.ok])
    caps = {(a, t): opts.cap for a in opts.arms for t in opts.tasks}
    for cell in cells:
        done = [
            ArmOutcome.from_dict(ran[j.name].detail)
            for j in jobs[cell.id]
            if j.name in ran and ran[j.name].ok
        ]
        result.outcomes[cell.id] = done
        write_comparison(done, caps, out / SWEEP_CELLS_DIR / cell.id)
    result.files = write_sweep(result, axes, caps)
    return result


def sweep_frame(result: SweepResult, axes: tuple[GridAxis, ...]) -> pd.DataFrame:
    """``sweep.csv``: the cell, one column per grid key, then the comparison's columns."""
    frames = []
    for cell in result.cells:
        frame = comparison_frame(result.outcomes.get(cell.id, []))
        values = dict(cell.values)
        for i, axis in enumerate(axes):
            frame.insert(i, axis.key, values[axis.key])
        frame.insert(0, "cell", cell.id)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def write_sweep(
    result: SweepResult, axes: tuple[GridAxis, ...], caps: dict[tuple[str, int], int]
) -> list[Path]:
    """``sweep.csv``, ``sweep_stats.csv``, the figures and ``sweep.md`` (module docstring)."""
    out = result.out
    frame = sweep_frame(result, axes)
    atomic_write_with(out / SWEEP_FILE, lambda tmp: frame.to_csv(tmp, index=False), replace=True)
    files = [out / SWEEP_FILE]
    if frame.empty or REFERENCE_ARM not in set(frame["arm"]):
        return files
    keys = ["cell", *(a.key for a in axes)]
    per_endpoint = {
        e: ratio_to_reference(frame, caps, keys=keys, source=str(out / SWEEP_FILE), endpoint=e)
        for e in ENDPOINTS
    }
    ratios = pd.concat([r.assign(endpoint=e) for e, r in per_endpoint.items()], ignore_index=True)
    ratios = ratios[["endpoint", *(c for c in ratios.columns if c != "endpoint")]]
    atomic_write_with(out / STATS_FILE, lambda tmp: ratios.to_csv(tmp, index=False), replace=True)
    files.append(out / STATS_FILE)
    for endpoint, table in per_endpoint.items():
        files += sweep_figures(
            table.drop(columns=["cell"]),
            out / FIGURES_DIR,
            keys=[a.key for a in axes],
            stem=f"sweep_{ENDPOINT_SLUGS[endpoint]}",
            caption=figure_caption(result, frame, endpoint),
        )
    atomic_write_text(out / WORDS_FILE, sweep_markdown(ratios, axes), replace=True)  # derived: rewritten
    files.append(out / WORDS_FILE)
    return files


def figure_caption(result: SweepResult, frame: pd.DataFrame, endpoint: str) -> str:
    """A ratio figure's caption: the endpoint, and on a second line the importance rule of each arm that
    stores the superposed action (an arm's own rule, or the cells' ``learning.coadaptive.importance``)."""
    protocol_rules = sorted({c.source.load().learning.coadaptive.importance for c in result.cells})
    rules = [
        f"{arm}: {'/'.join(protocol_rules) if ARMS[arm].importance == 'protocol' else ARMS[arm].importance}"
        for arm in dict.fromkeys(frame["arm"])
        if arm in ARMS and ARMS[arm].store_executed
    ]
    return f"endpoint: {endpoint}" + (f"\nimportance rule: {', '.join(rules)}" if rules else "")


def sweep_markdown(ratios: pd.DataFrame, axes: tuple[GridAxis, ...]) -> str:
    """Per endpoint, task and arm: the cells where it needs fewer episodes than the reference arm (the ratio's
    CI below 1), more (above 1), and where the data cannot tell (the CI crosses 1, or no median is
    reached). ``ratios``: the ``sweep_stats.csv`` table (with its ``endpoint`` column)."""
    grid = "; ".join(f"`{a.key}` = {', '.join(a.texts)}" for a in axes)
    lines = [
        f"# Sweep: where does the arm beat `{REFERENCE_ARM}`?",
        "",
        f"Grid: {grid}. In each cell every arm trained the same paired units (a participant and a PPO seed);",
        f"the ratio is the arm's Kaplan-Meier median episodes to success over `{REFERENCE_ARM}`'s, "
        "with a paired",
        "bootstrap 95 % CI; below 1 the arm needs fewer episodes. `sweep_stats.csv` has every number.",
        "Each endpoint has its own section and every number in it is of that endpoint.",
        "",
    ]
    for endpoint in dict.fromkeys(ratios["endpoint"]):
        lines += [f"## `{endpoint}`: {endpoint_words(endpoint)}", ""]
        lines += _endpoint_lines(ratios[ratios["endpoint"] == endpoint])
    return "\n".join(lines)


#: The three verdicts of a ratio and how ``sweep.md`` words them.
_VERDICT_WORDS = (
    ("faster", f"beats `{REFERENCE_ARM}`"),
    ("slower", f"is slower than `{REFERENCE_ARM}`"),
    ("cannot tell", f"cannot be told from `{REFERENCE_ARM}`"),
)


def _endpoint_lines(ratios: pd.DataFrame) -> list[str]:
    """The per-task verdicts of one endpoint's ratios."""
    lines: list[str] = []
    for task in sorted(set(ratios["task"].astype(int))):
        lines.append(f"### Task {task}")
        lines.append("")
        at_task = ratios[ratios["task"] == task]
        for arm in dict.fromkeys(at_task["arm"]):
            rows = at_task[at_task["arm"] == arm]
            parts = []
            for verdict, words in _VERDICT_WORDS:
                cells = [f"{r.cell} ({r.reported})" for r in rows.itertuples() if r.verdict == verdict]
                if cells:
                    parts.append(f"{words} in {len(cells)} of {len(rows)} cells: " + "; ".join(cells))
            lines.append(f"- **`{arm}`** " + ". It ".join(parts) + ".")
        lines.append("")
    return lines


def load_settings(out: Path) -> dict:
    """The ``sweep.json`` of a sweep folder (for ``coadapt bench sweep --from``)."""
    path = out / SETTINGS_FILE
    if not path.is_file():
        raise ProtocolError(f"{out}: not a sweep folder (no {SETTINGS_FILE})")
    return read_json_object(path, "sweep settings file")
