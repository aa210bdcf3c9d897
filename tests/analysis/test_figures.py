"""Print-ready figures: PDF + >= 300 dpi PNG, no empty figure, the layout choices of the issue."""

from __future__ import annotations

import errno
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from coadapt_study.analysis.api import analyze
from coadapt_study.analysis.figures import DPI, condition_colours
from coadapt_study.analysis.figures import _save as save_figure
from coadapt_study.analysis.likert import level_table
from coadapt_study.analysis.loading import load_study
from coadapt_study.errors import RecordingError
from coadapt_study.testing.fake_cohort import generate_cohort

from .conftest import episode_row


def test_every_figure_is_a_vector_pdf_and_a_png_of_at_least_300_dpi(small_result):
    assert small_result.figures
    for name, png in small_result.figures.items():
        pdf = png.with_suffix(".pdf")
        assert pdf.read_bytes()[:5] == b"%PDF-", name
        with Image.open(png) as im:
            assert min(im.info["dpi"]) >= 299.5, name
            assert im.size[0] >= 5 * 300, name
        assert pdf in small_result.written


def test_curves_without_baseline_have_no_repeated_log_panel(tmp_path):
    cohort = generate_cohort(
        tmp_path / "c", participants=2, tasks=1, episodes=3, steps=30, seed=2, baseline_seeds=0, retrain=False
    )
    result = analyze(cohort.data, None, tmp_path / "out")
    with Image.open(result.figures["curves_task1"]) as im:
        width_in = im.size[0] / DPI
    assert width_in < 8  # one panel (6.8 in), not the two-panel 12.5 in layout


def test_figures_without_data_are_skipped_and_the_report_says_so(make_root, tmp_path):
    rows = [episode_row("P01", "visual", 1, "human", 1)]  # no test episode, no answers
    root = make_root({"P01": {"condition": "visual", "episodes": rows, "answers": []}}, tasks=1, episodes=1)
    result = analyze(root, None, tmp_path / "out")
    assert "likert" not in result.figures and "force_error_task1" not in result.figures
    assert not (tmp_path / "out" / "likert.png").exists()
    assert set(result.skipped_figures) >= {"likert", "force_error_task1"}
    text = result.report.read_text(encoding="utf-8")
    assert "No Likert figure: no post-questionnaire Likert answers." in text
    assert "No figure: no test-episode traces in task 1." in text


def test_likert_levels_are_shares_of_each_answer_per_condition(small_cohort):
    study = load_study(small_cohort.data)
    levels = level_table(study.post_answers, study.items, list(study.conditions))
    answered = levels.loc[levels["n"] > 0]
    totals = answered[[f"pct_{v}" for v in range(1, 6)]].sum(axis=1)
    assert np.allclose(totals, 100.0)
    assert set(levels["condition"]) == set(study.conditions)


def test_condition_colours_are_fixed_by_protocol_order_and_distinct():
    colours = condition_colours(["vibrotactile_visual", "visual"])
    assert colours["vibrotactile_visual"] != colours["visual"]
    assert condition_colours(["vibrotactile_visual", "visual", "x"])["visual"] == colours["visual"]


def test_a_full_disk_while_saving_a_figure_is_one_line_and_leaves_no_partial_file(tmp_path, monkeypatch):
    fig = Figure()

    def full_disk(self, fname, **kwargs):
        Path(fname).write_bytes(b"\x89PNG half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", full_disk)
    with pytest.raises(RecordingError, match=r"km_task1\.png: cannot write: No space left on device$"):
        save_figure(fig, tmp_path / "km_task1.png")
    assert list(tmp_path.iterdir()) == []
