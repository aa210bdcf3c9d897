"""Result tables of the README and the docs, rendered from the CSVs they are made of.

A shipped result is a folder ``docs/results/<name>/`` (:func:`ship_results`): the small tables a command
wrote (``comparison.csv``, ``comparison_stats.csv``, ``sweep.csv``, ``sweep_stats.csv``, ``power.csv``,
``power_pools.csv``; from a ``coadapt simulate`` output, its ``analysis/`` tables of
:data:`SIMULATION_TABLES` beside the arms' comparison), its settings file, the per-episode forces of
its arm runs (``forces.csv``, ``ratchet.csv``: :mod:`coadapt_study.analysis.force_trajectory`), and a
``README.md`` with the exact command that made them, the importance rule and the endpoint. A Markdown
page shows a result only between two marker comments::

    <!-- results table: docs/results/task1/comparison_stats.csv columns=arm,reported where=test:km_median -->
    | arm | reported |
    ...
    <!-- end results table -->

Both markers start their line (an indented one, e.g. in a code example, is text); the opening marker
is one line: the CSV's path from the repository root, then ``key=value`` items
(quoted where a value has spaces): ``columns=a,b``, ``headers="arm,KM median [95 % CI]"``, and any number
of ``where=column:value``. The text between them is :func:`render_table` of the marker: the rows
of the CSV that match every ``where=column:value`` (``value`` may list alternatives as ``a|b``), in file
order, and the cells of ``columns`` exactly as the CSV holds them (read as text, so no number is
reformatted, rounded or typed). ``headers`` renames the columns in the header row. :func:`render_file`
rewrites every such table of a page; :func:`stale_tables` lists the tables that differ from their CSV,
which is what the tests and ``coadapt results render --check`` hold equal to nothing.
"""

from __future__ import annotations

import re
import shlex
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from coadapt_study.analysis.comparison.rule_diagnostics import RULE_SUMMARY_FILE, summarise_rule_diagnostics
from coadapt_study.analysis.force_trajectory import write_force_tables
from coadapt_study.errors import AnalysisError
from coadapt_study.recording.atomic import atomic_write_bytes, atomic_write_text, read_regular_bytes
from coadapt_study.recording.records import SIMULATION_ANALYSIS_DIR, SIMULATION_JOBS_FILE

OPEN = "<!-- results table:"
CLOSE = "<!-- end results table -->"
_BLOCK = re.compile(
    r"^(<!-- results table:(?P<spec>[^\n]*?)-->)\n(?P<body>.*?)(?:\n)?^" + re.escape(CLOSE), flags=re.S | re.M
)
#: The tables a shipped result keeps (those the command wrote), and the settings files beside them.
SHIPPED_TABLES = (
    "comparison.csv",
    "comparison_stats.csv",
    "sweep.csv",
    "sweep_stats.csv",
    "power.csv",
    "power_pools.csv",
)
#: What a shipped ``coadapt simulate`` result keeps of its ``analysis/`` besides the comparison's tables:
#: the cohort's aggregates that the README quotes (``coadapt analyze``'s episodes to success, success
#: rates, planned tests and retraining, and the reproduction report), no participant's own rows.
SIMULATION_TABLES = (
    "success_episodes.csv",
    "success_rates.csv",
    "stats.csv",
    "retrain.csv",
    "reproduction.csv",
)
SHIPPED_SETTINGS = ("comparison.json", "sweep.json")
RESULT_README = "README.md"
RESULTS_DIR = "docs/results"


@dataclass(frozen=True, slots=True)
class TableSpec:
    """What one marker asks for: the CSV (relative to the repository root), its columns and row filter."""

    csv: str
    columns: tuple[str, ...]
    headers: tuple[str, ...]
    where: tuple[tuple[str, tuple[str, ...]], ...]


def parse_marker(text: str, where: str = "marker") -> TableSpec:
    """The :class:`TableSpec` of a marker's text (what follows ``results table:``).

    Raises:
        AnalysisError: no CSV path, an item that is not ``key=value``, an unknown key, no ``columns``, or
            ``headers`` of another length; the message names ``where``.
    """
    try:
        parts = shlex.split(text)
    except ValueError as exc:
        raise AnalysisError(f"{where}: cannot read the results-table marker ({exc})") from None
    if not parts or "=" in parts[0]:
        raise AnalysisError(f"{where}: a results-table marker starts with the CSV path")
    columns: tuple[str, ...] = ()
    headers: tuple[str, ...] = ()
    filters: list[tuple[str, tuple[str, ...]]] = []
    for item in parts[1:]:
        key, sep, value = item.partition("=")
        if not sep:
            raise AnalysisError(f"{where}: {item!r} is not key=value (keys: columns, headers, where)")
        if key == "columns":
            columns = tuple(c.strip() for c in value.split(","))
        elif key == "headers":
            headers = tuple(h.strip() for h in value.split(","))
        elif key == "where":
            column, colon, wanted = value.partition(":")
            if not colon:
                raise AnalysisError(f"{where}: where={value!r} must be column:value")
            filters.append((column, tuple(wanted.split("|"))))
        else:
            raise AnalysisError(f"{where}: unknown key {key!r} (keys: columns, headers, where)")
    if not columns:
        raise AnalysisError(f"{where}: the marker names no columns (columns=a,b,c)")
    if headers and len(headers) != len(columns):
        raise AnalysisError(f"{where}: {len(headers)} headers for {len(columns)} columns")
    return TableSpec(parts[0], columns, headers or columns, tuple(filters))


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_table(spec: TableSpec, root: Path) -> str:
    """The Markdown table of ``spec``'s CSV (under ``root``): header, rule and one line per matching row.

    Raises:
        AnalysisError: the CSV is missing, a named column is not in it, or no row matches.
    """
    path = Path(root) / spec.csv
    if not path.is_file():
        raise AnalysisError(f"{spec.csv}: no such results table (under {root})")
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    for column in (*spec.columns, *(c for c, _ in spec.where)):
        if column not in frame.columns:
            raise AnalysisError(f"{spec.csv}: no column {column!r} (it has {', '.join(frame.columns)})")
    for column, wanted in spec.where:
        frame = frame[frame[column].isin(wanted)]
    if frame.empty:
        shown = " ".join(f"{c}:{'|'.join(v)}" for c, v in spec.where)
        raise AnalysisError(f"{spec.csv}: no row matches {shown}")
    lines = ["| " + " | ".join(_cell(h) for h in spec.headers) + " |", "|" + "---|" * len(spec.columns)]
    for values in frame[list(spec.columns)].itertuples(index=False):
        lines.append("| " + " | ".join(_cell(str(v)) for v in values) + " |")
    return "\n".join(lines)


@dataclass(frozen=True, slots=True)
class Block:
    """One results table of a page: its marker's spec, the line it starts on, its text and the CSV's."""

    spec: TableSpec
    line: int
    body: str
    rendered: str


def blocks(text: str, root: Path, where: str = "page") -> list[Block]:
    """Every results table of ``text``, with what its CSV renders to.

    Raises:
        AnalysisError: a marker without its end marker, or one :func:`parse_marker` or
            :func:`render_table` refuses; the message names ``where`` and the line.
    """
    found: list[Block] = []
    spans = []
    for match in _BLOCK.finditer(text):
        line = text.count("\n", 0, match.start()) + 1
        spec = parse_marker(match.group("spec"), f"{where}:{line}")
        found.append(Block(spec, line, match.group("body"), render_table(spec, root)))
        spans.append((match.start(), match.end()))
    for opening in re.finditer("^" + re.escape(OPEN), text, flags=re.M):
        if not any(start <= opening.start() < end for start, end in spans):
            line = text.count("\n", 0, opening.start()) + 1
            raise AnalysisError(f"{where}:{line}: a results-table marker without its line {CLOSE}")
    return found


def render_text(text: str, root: Path, where: str = "page") -> str:
    """``text`` with every results table replaced by what its CSV renders to."""

    def fill(match: re.Match) -> str:
        line = text.count("\n", 0, match.start()) + 1
        spec = parse_marker(match.group("spec"), f"{where}:{line}")
        return f"{match.group(1)}\n{render_table(spec, root)}\n{CLOSE}"

    blocks(text, root, where)  # every marker checked (and closed) before anything is replaced
    return _BLOCK.sub(fill, text)


def render_file(page: Path, root: Path) -> bool:
    """Rewrite the results tables of ``page`` from their CSVs; True when the page changed."""
    text = page.read_text(encoding="utf-8")
    new = render_text(text, root, str(page))
    if new != text:
        atomic_write_text(page, new, replace=True)
    return new != text


def stale_tables(pages: Iterable[Path], root: Path) -> list[str]:
    """One line per results table of ``pages`` that differs from its CSV: ``page:line: csv``."""
    stale = []
    for page in pages:
        for block in blocks(page.read_text(encoding="utf-8"), root, str(page)):
            if block.body != block.rendered:
                stale.append(f"{page}:{block.line}: the table differs from {block.spec.csv}")
    return stale


def documentation_pages(root: Path) -> list[Path]:
    """The pages that may show results: ``README.md`` and ``docs/**/*.md`` under ``root``."""
    root = Path(root)
    pages = [root / "README.md"] if (root / "README.md").is_file() else []
    return pages + sorted((root / "docs").rglob("*.md"))


def result_folder(root: Path, name: str) -> Path:
    """``<root>/docs/results/<name>``; ``name`` must be one plain folder name.

    Raises:
        AnalysisError: ``name`` is empty, has a path separator, or starts with a dot.
    """
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", name):
        raise AnalysisError(f"--name {name!r}: a result's name is one folder name (letters, digits, . _ -)")
    return Path(root) / RESULTS_DIR / name


def table_source(source: Path) -> tuple[Path, tuple[str, ...]]:
    """Where the tables of the output folder ``source`` are, and their names: a ``coadapt simulate``
    output (its jobs file and ``analysis/``) keeps them in ``analysis/``, with :data:`SIMULATION_TABLES`
    beside :data:`SHIPPED_TABLES`; any other output keeps :data:`SHIPPED_TABLES` in ``source`` itself."""
    source = Path(source)
    analysis = source / SIMULATION_ANALYSIS_DIR
    if (source / SIMULATION_JOBS_FILE).is_file() and analysis.is_dir():
        return analysis, (*SHIPPED_TABLES, *SIMULATION_TABLES)
    return source, SHIPPED_TABLES


def ship_results(
    source: Path,
    target: Path,
    *,
    command: str,
    rule: str,
    endpoint: str,
    replace: bool = False,
) -> list[Path]:
    """Copy the result tables and settings a command wrote into ``source`` (:func:`table_source`) to
    ``target``, with a ``README.md`` that records ``command``, the importance ``rule`` and the
    ``endpoint``; the files written. Where the tables' folder holds its arm runs beside
    ``comparison.csv`` (a comparison's or a sweep's; a simulation keeps them apart, and reads its
    PPO-alone arm from the baselines, so it ships its tables alone), ``forces.csv`` and ``ratchet.csv``
    are computed from their learning curves
    (:func:`coadapt_study.analysis.force_trajectory.write_force_tables`), and where it holds
    ``arm_diagnostics.csv`` (per cell, in a sweep), its per-arm summary ``rule_diagnostics.csv``
    (3 significant digits)
    (:func:`coadapt_study.analysis.comparison.rule_diagnostics.summarise_rule_diagnostics`).

    Raises:
        AnalysisError: ``source`` holds none of its tables (:func:`table_source`), an empty ``command``,
            ``rule`` or ``endpoint``, or ``target`` already holds a result and ``replace`` is False.
    """
    target = Path(target)
    source, names = table_source(source)
    tables = [source / name for name in names if (source / name).is_file()]
    if not tables:
        raise AnalysisError(f"{source}: holds no result table ({', '.join(names)})")
    for what, value in (("command", command), ("rule", rule), ("endpoint", endpoint)):
        if not value.strip():
            raise AnalysisError(f"ship results: give the {what} the result was made with")
    if (target / RESULT_README).exists() and not replace:
        raise AnalysisError(f"{target}: already holds a shipped result; pass replace to write over it")
    target.mkdir(parents=True, exist_ok=True)
    written = []
    for path in [*tables, *(source / n for n in SHIPPED_SETTINGS if (source / n).is_file())]:
        atomic_write_bytes(target / path.name, read_regular_bytes(path), replace=True)
        written.append(target / path.name)
    written += write_force_tables(source, target)
    summary = summarise_rule_diagnostics(source)
    if summary is not None:
        out = target / RULE_SUMMARY_FILE
        # a summary for reading: 3 significant digits, as comparison.md prints it
        atomic_write_text(out, summary.to_csv(index=False, float_format="%.3g"), replace=True)
        written.append(out)
    readme = target / RESULT_README
    atomic_write_text(
        readme, _readme(target.name, command, rule, endpoint, [p.name for p in written]), replace=True
    )
    return [*written, readme]


def _readme(name: str, command: str, rule: str, endpoint: str, files: Sequence[str]) -> str:
    return "\n".join(
        [
            f"# Result `{name}`",
            "",
            "Made by this command (from the repository root):",
            "",
            f"    {command}",
            "",
            "- importance rule (`learning.coadaptive.importance` of the protocol; the `coadaptive_*` arms "
            f"fix their own): `{rule}`",
            f"- endpoint of the numbers the docs quote: `{endpoint}`",
            "- files: " + ", ".join(f"`{f}`" for f in files),
            "",
            "The tables of the README and the docs that show this result are rendered from these files "
            "(`coadapt results render`); a test fails when they differ.",
            "",
        ]
    )
