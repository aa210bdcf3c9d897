"""The Kaplan–Meier figure: written as PDF and 300 dpi PNG, one curve per arm, the axis it needs."""

from __future__ import annotations

import pytest
from PIL import Image

from coadapt_study.analysis.comparison import km_curves as km
from coadapt_study.errors import AnalysisError


def _drawn(monkeypatch) -> list:
    """Capture the axes each figure is drawn on (the figure is still written)."""
    seen = []
    real = km._save

    def keep(fig, path):
        seen.append(fig.axes[0])
        return real(fig, path)

    monkeypatch.setattr(km, "_save", keep)
    return seen


def test_the_figure_is_written_as_pdf_and_300_dpi_png(tmp_path, frame_of):
    frame = frame_of({"ppo_only": [10, 14, None], "coadaptive": [2, 3, 5]})
    png = km.km_figure(frame, 30, 1, tmp_path / "km_task1")
    assert png == tmp_path / "km_task1.png"
    pdf = tmp_path / "km_task1.pdf"
    assert pdf.stat().st_size > 5000 and pdf.read_bytes().startswith(b"%PDF")
    with Image.open(png) as image:
        dpi = image.info["dpi"]
        assert round(dpi[0]) == 300 and image.size[0] >= 7 * 300
        assert len(image.getcolors(1 << 20) or []) > 50  # not a blank canvas


def test_one_curve_per_arm_with_its_numbers_in_the_legend(tmp_path, frame_of, monkeypatch):
    seen = _drawn(monkeypatch)
    frame = frame_of({"ppo_only": [10, 14, None], "coadaptive": [2, 3, 5], "dapg": [None, None, 4]})
    km.km_figure(frame, 30, 1, tmp_path / "km")
    (ax,) = seen
    labels = [line.get_label() for line in ax.get_lines() if not line.get_label().startswith("_")]
    assert labels == [
        "ppo_only (cap 30): 2/3, 14 [10, not reached]",
        "coadaptive (cap 30): 3/3, 3 [2, 5]",
        "dapg (cap 30): 1/3, not reached (> 30) [4, not reached]",
    ]
    assert ax.get_xscale() == "linear"


def test_a_long_reference_cap_beside_early_successes_gets_a_log_axis(tmp_path, frame_of, monkeypatch):
    seen = _drawn(monkeypatch)
    frame = frame_of({"ppo_only": [120, 300, None], "coadaptive": [2, 3, 5]})
    km.km_figure(frame, {("ppo_only", 1): 600, ("coadaptive", 1): 40}, 1, tmp_path / "km")
    km.km_figure(frame, {("ppo_only", 1): 600, ("coadaptive", 1): 40}, 1, tmp_path / "lin", log_x=False)
    assert [ax.get_xscale() for ax in seen] == ["log", "linear"]


def test_a_task_without_runs_is_a_one_line_error(tmp_path, frame_of):
    with pytest.raises(AnalysisError, match=r"comparison.csv: no run of task 2 to draw \(tasks: \[1\]\)"):
        km.km_figure(frame_of({"ppo_only": [3]}), 30, 2, tmp_path / "km_task2")


def test_each_endpoint_is_drawn_from_its_column_and_named_in_the_title(tmp_path, frame_of, monkeypatch):
    seen = _drawn(monkeypatch)
    sustained = {"ppo_only": [12, None, None], "coadaptive": [4, 6, 9]}
    frame = frame_of({"ppo_only": [10, 14, None], "coadaptive": [2, 3, 5]}, sustained=sustained)
    km.km_figure(frame, 30, 1, tmp_path / "first")
    km.km_figure(
        frame, 30, 1, tmp_path / "sustained", endpoint="episodes_to_sustained_success", sustain_tests=2
    )
    first, later = seen
    assert "first successful test" in first.get_title() and "episodes_to_first_success" in first.get_title()
    assert "3 consecutive successful tests" in later.get_title()
    assert "episodes_to_sustained_success" in later.get_title()
    labels = [t.get_text() for t in later.figure.legends[0].get_texts()]
    assert any(t.startswith("coadaptive (cap 30): 3/3, 6") for t in labels)  # the sustained median
    assert any(t.startswith("ppo_only (cap 30): 1/3") for t in labels)
