"""Result tables in the README and the docs are rendered from their CSVs, and a test holds them equal."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from coadapt_study.analysis.comparison.arm_stats import comparison_stats
from coadapt_study.analysis.comparison.ratio import ratio_to_reference
from coadapt_study.analysis.results_tables import (
    CLOSE,
    blocks,
    documentation_pages,
    parse_marker,
    render_file,
    render_text,
    result_folder,
    ship_results,
    stale_tables,
)
from coadapt_study.cli.app import app
from coadapt_study.errors import AnalysisError
from tests.analysis.comparison.conftest import build_frame

REPO = Path(__file__).resolve().parents[2]
REF = [4, 6, 8, 10, 12, None, None, None, None, None]
ARM = [1, 1, 2, 2, 3, 3, 4, 4, 5, 5]
MARKER = (
    "<!-- results table: docs/results/fixture/comparison_stats.csv columns=arm,test,reported "
    'where=test:km_median|paired_probability_of_improvement headers="arm,test,value [95 % CI]" -->'
)


@pytest.fixture
def result(tmp_path: Path) -> Path:
    """A fixture result made here: a comparison's tables written by the toolkit, shipped into a repo."""
    run = tmp_path / "run"
    run.mkdir()
    frame = build_frame({"ppo_only": REF, "coadaptive": ARM})
    frame.to_csv(run / "comparison.csv", index=False)
    comparison_stats(frame, 40, n_boot=400).to_csv(run / "comparison_stats.csv", index=False)
    ratio_to_reference(frame, 40, n_boot=400, keys=[]).to_csv(run / "sweep_stats.csv", index=False)
    root = tmp_path / "repo"
    ship_results(run, result_folder(root, "fixture"), command="coadapt compare --task 1 --out run",
                 rule="decoupled", endpoint="episodes_to_sustained_success")  # fmt: skip
    return root


def _page(root: Path, body: str = "stale") -> Path:
    page = root / "docs" / "page.md"
    page.write_text(f"# Results\n\nText before.\n\n{MARKER}\n{body}\n{CLOSE}\n\nText after.\n", "utf-8")
    return page


def test_a_rendered_table_is_the_csvs_rows_and_cells_as_written(result):
    page = _page(result)
    assert render_file(page, result) and not render_file(page, result)  # rendered once, then stable
    text = page.read_text(encoding="utf-8")
    stats = pd.read_csv(result / "docs/results/fixture/comparison_stats.csv", dtype=str, na_filter=False)
    wanted = stats[stats["test"].isin(["km_median", "paired_probability_of_improvement"])]
    lines = text.split(MARKER + "\n", 1)[1].split("\n" + CLOSE, 1)[0].splitlines()
    assert lines[0] == "| arm | test | value [95 % CI] |" and lines[1] == "|---|---|---|"
    assert lines[2:] == [f"| {r.arm} | {r.test} | {r.reported} |" for r in wanted.itertuples()]
    assert len(lines) == 2 + 3  # two KM medians and the arm's paired probability of improvement
    assert text.startswith("# Results\n\nText before.\n\n") and text.endswith(f"{CLOSE}\n\nText after.\n")


def test_a_table_that_differs_from_its_csv_is_reported_with_its_page_and_line(result):
    page = _page(result)
    render_file(page, result)
    assert stale_tables([page], result) == []
    text = page.read_text(encoding="utf-8")
    row = next(line for line in text.splitlines() if line.startswith("| coadaptive | km_median"))
    page.write_text(text.replace(row, row.replace("| coadaptive |", "| coadaptive (typed) |")), "utf-8")
    assert stale_tables([page], result) == [
        f"{page}:5: the table differs from docs/results/fixture/comparison_stats.csv"
    ]
    (result / "docs/results/fixture/comparison_stats.csv").write_text("arm,test,reported\nx,km_median,1\n")
    render_file(page, result)
    assert "| x | km_median | 1 |" in page.read_text(encoding="utf-8")


def test_bad_markers_are_one_line_errors_naming_the_page_and_line(result):
    with pytest.raises(AnalysisError, match=r"page\.md:3: a results-table marker without its line"):
        render_text("a\n\n" + MARKER + "\n| x |\n", result, "page.md")
    with pytest.raises(AnalysisError, match="no column 'nope'"):
        render_text(MARKER.replace("columns=arm", "columns=nope") + "\n" + CLOSE, result)
    with pytest.raises(AnalysisError, match="no row matches test:absent"):
        absent = MARKER.replace("km_median|paired_probability_of_improvement", "absent")
        render_text(absent + "\n" + CLOSE, result)
    with pytest.raises(AnalysisError, match="no such results table"):
        render_text(MARKER.replace("fixture", "missing") + "\n" + CLOSE, result)
    indented = "An example:\n\n    " + MARKER + "\n    | x |\n"
    assert render_text(indented, result) == indented  # a marker in a code example is text
    with pytest.raises(AnalysisError, match="unknown key 'sort'"):
        parse_marker("docs/results/x.csv columns=a sort=a")
    with pytest.raises(AnalysisError, match="2 headers for 1 columns"):
        parse_marker("docs/results/x.csv columns=a headers=b,c")


def test_a_shipped_result_records_its_command_rule_and_endpoint_and_is_not_overwritten(result, tmp_path):
    folder = result / "docs" / "results" / "fixture"
    assert sorted(p.name for p in folder.iterdir()) == [
        "README.md", "comparison.csv", "comparison_stats.csv", "sweep_stats.csv",
    ]  # fmt: skip
    readme = (folder / "README.md").read_text(encoding="utf-8")
    assert "    coadapt compare --task 1 --out run" in readme
    assert "`decoupled`" in readme and "`episodes_to_sustained_success`" in readme
    with pytest.raises(AnalysisError, match="already holds a shipped result"):
        ship_results(tmp_path / "run", folder, command="c", rule="r", endpoint="e")
    with pytest.raises(AnalysisError, match="holds no result table"):
        ship_results(tmp_path, folder, command="c", rule="r", endpoint="e", replace=True)
    with pytest.raises(AnalysisError, match="give the rule"):
        ship_results(tmp_path / "run", folder, command="c", rule=" ", endpoint="e", replace=True)
    with pytest.raises(AnalysisError, match="one folder name"):
        result_folder(result, "../elsewhere")


def test_coadapt_results_render_check_exits_1_on_a_stale_table_and_render_fixes_it(result):
    page = _page(result)
    runner = CliRunner()
    checked = runner.invoke(app, ["results", "render", "--check", "--root", str(result), "--page", str(page)])
    assert checked.exit_code == 1 and "the table differs from" in checked.output
    rendered = runner.invoke(app, ["results", "render", "--root", str(result), "--page", str(page)])
    assert rendered.exit_code == 0 and "1 of 1 page(s) rewritten" in rendered.output
    again = runner.invoke(app, ["results", "render", "--check", "--root", str(result)])
    assert again.exit_code == 0 and "every results table equals its CSV" in again.output
    bad = runner.invoke(app, ["results", "ship", str(result), "--name", "x", "--command", "c", "--rule", "r",
                              "--endpoint", "e", "--root", str(result)])  # fmt: skip
    assert bad.exit_code == 2 and "holds no result table" in bad.output


def test_every_results_table_of_the_readme_and_docs_equals_its_csv():
    pages = documentation_pages(REPO)
    assert REPO / "README.md" in pages and REPO / "docs" / "power.md" in pages
    assert stale_tables(pages, REPO) == []


def test_every_csv_a_results_table_names_is_tracked_by_git():
    named = {b.spec.csv for page in documentation_pages(REPO) for b in blocks(page.read_text("utf-8"), REPO)}
    if not named:
        pytest.skip("no page shows a rendered results table yet")
    tracked = subprocess.run(["git", "ls-files", *sorted(named)], cwd=REPO, capture_output=True, text=True)
    assert set(tracked.stdout.split()) == named


def _shipped(name: str) -> list[Path]:
    return sorted((REPO / "docs" / "results").glob(f"*/{name}"))


def test_no_shipped_sweep_stats_has_a_verdict_over_undefined_resamples_or_a_zero_bound():
    tables = _shipped("sweep_stats.csv")
    if not tables:
        pytest.skip("no sweep result is shipped yet")
    for path in tables:
        stats = pd.read_csv(path)
        decided = stats[stats["verdict"] != "cannot tell"]
        assert (decided["undefined_share"] <= 0.025).all(), path
        assert not (stats["ci_low"] == 0.0).any(), path
        assert "∞" not in " ".join(stats["reported"].astype(str)), path


def test_every_shipped_result_says_what_made_it():
    readmes = [p.parent / "README.md" for p in (REPO / "docs" / "results").glob("*/*.csv")]
    if not readmes:
        pytest.skip("no result is shipped yet")
    for readme in set(readmes):
        text = readme.read_text(encoding="utf-8")
        assert "Made by this command" in text and "importance rule" in text and "endpoint" in text, readme
