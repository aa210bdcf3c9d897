"""The documentation site builds with ``mkdocs build --strict`` (any warning fails), with the generated
pages in it; the hand-written analysis page names every table and figure ``coadapt analyze`` writes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from coadapt_study.analysis.api import analyze
from coadapt_study.docsite.hooks import api_nav, generated_pages
from coadapt_study.testing.fake_cohort import generate_cohort

REPO = Path(__file__).resolve().parents[2]


def test_the_site_builds_strictly_with_the_generated_pages(tmp_path):
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    build = [
        sys.executable,
        "-m",
        "mkdocs",
        "build",
        "--strict",
        "-f",
        str(REPO / "mkdocs.yml"),
        "-d",
        str(site),
    ]
    done = subprocess.run(build, cwd=REPO, env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    for path in generated_pages():
        html = site / path.removesuffix(".md").removesuffix("/index") / "index.html"
        assert html.is_file() or (site / path.replace(".md", ".html")).is_file(), path
    protocol = (site / "reference" / "protocol" / "index.html").read_text(encoding="utf-8")
    assert "TaskReference" in protocol and "duration_s" in protocol
    data = (site / "reference" / "data" / "index.html").read_text(encoding="utf-8")
    assert "force_mae_ratio" in data and "1/s^2" in data
    for image in ("consent.png", "questionnaire-item.png", "task-screen.png"):
        assert (site / "images" / image).is_file()


def test_the_api_nav_lists_a_page_per_package():
    nav = api_nav()
    assert nav[0] == {"Overview": "api/index.md"} and {"recording": "api/recording.md"} in nav


def test_the_analysis_page_names_every_table_and_figure_the_analysis_writes(tmp_path):
    cohort = generate_cohort(tmp_path / "cohort", participants=4, tasks=2, episodes=3, steps=20)
    result = analyze(cohort.data, cohort.baseline, tmp_path / "analysis")
    page = (REPO / "docs" / "analysing.md").read_text(encoding="utf-8")
    for name in result.tables:
        assert f"`{name}.csv`" in page, name
    for name in result.figures:
        assert f"`{name.replace('task1', 'task<T>').replace('task2', 'task<T>')}`" in page, name
    assert len(result.figures) >= 4
