"""Heat maps and line plots of the median ratios: written, marked where the CI contains 1, named per key."""

from __future__ import annotations

import pandas as pd
import pytest
from matplotlib.patches import Rectangle
from PIL import Image

from coadapt_study.analysis.comparison import ratio_figures as rf
from coadapt_study.analysis.comparison.ratio import ratio_to_reference
from coadapt_study.errors import AnalysisError

REF = [4, 6, 8, 10, 12, 14, 16, 18, 20, 22]


@pytest.fixture
def ratios(frame_of) -> pd.DataFrame:
    """A 3 x 2 grid: coadaptive twice as fast at share 0.2, like the reference at 0.5, slower at 0.8."""
    arms = {0.2: [v // 2 for v in REF], 0.5: REF, 0.8: [v + 10 for v in REF]}
    cells = []
    for i, (share, std) in enumerate((s, d) for s in arms for d in (-1.0, 0.0)):
        cell = frame_of({"ppo_only": REF, "coadaptive": arms[share], "dapg": [None] * 10})
        cells.append(cell.assign(cell=i, **{"regime.human_share": share, "learning.ppo.log_std_init": std}))
    return ratio_to_reference(pd.concat(cells, ignore_index=True), 40, n_boot=300)


def _captured(monkeypatch) -> list:
    seen = []
    real = rf._save

    def keep(fig, path):
        seen.append(fig.axes[0])
        return real(fig, path)

    monkeypatch.setattr(rf, "_save", keep)
    return seen


def test_a_heat_map_is_written_and_hatches_the_cells_whose_ci_contains_one(ratios, tmp_path, monkeypatch):
    seen = _captured(monkeypatch)
    sub = ratios[ratios["arm"] == "coadaptive"]
    png = rf.ratio_heatmap(
        sub, "regime.human_share", "learning.ppo.log_std_init", 1, "coadaptive", tmp_path / "h"
    )
    assert png.exists() and png.with_suffix(".pdf").stat().st_size > 5000
    with Image.open(png) as image:
        assert round(image.info["dpi"][0]) == 300
    (ax,) = seen
    hatched = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_hatch()]
    assert len(hatched) == int(sub["crosses_one"].sum()) == 2  # the two cells at share 0.5
    texts = [t.get_text() for t in ax.texts]
    assert any(t.startswith("0.50\n[0.5, 0.5]") for t in texts)


def test_a_line_plot_has_one_series_per_arm_and_hollow_markers_where_it_cannot_tell(
    ratios, tmp_path, monkeypatch
):
    seen = _captured(monkeypatch)
    sub = ratios[ratios["learning.ppo.log_std_init"] == 0.0]
    png = rf.ratio_lineplot(sub, "regime.human_share", 1, tmp_path / "line")
    assert png.exists()
    (ax,) = seen
    assert ax.get_yscale() == "log"
    series = [line.get_label() for line in ax.get_lines() if not line.get_label().startswith("_")]
    assert series == ["coadaptive", "dapg"]
    hollow = [m for m in ax.get_lines() if m.get_marker() == "o" and m.get_markerfacecolor() == "white"]
    assert len(hollow) == 1  # coadaptive at share 0.5
    assert sum(1 for m in ax.get_lines() if m.get_marker() == "^") == 3  # dapg: never reached, a bound


def test_another_varying_key_must_be_fixed_first(ratios, tmp_path):
    with pytest.raises(AnalysisError, match=r"ratios vary in 'learning\.ppo\.log_std_init' too"):
        rf.ratio_lineplot(ratios, "regime.human_share", 1, tmp_path / "x")
    with pytest.raises(AnalysisError, match="no ratio for task 2"):
        rf.ratio_lineplot(ratios, "regime.human_share", 2, tmp_path / "x")


def test_sweep_figures_draw_a_heat_map_per_arm_for_two_keys_and_a_line_plot_for_one(ratios, tmp_path):
    two = rf.sweep_figures(ratios, tmp_path / "two")
    assert [p.name for p in two] == [
        "sweep_task1_coadaptive_regime-human_share_x_learning-ppo-log_std_init.png",
        "sweep_task1_dapg_regime-human_share_x_learning-ppo-log_std_init.png",
    ]
    one_key = ratios[ratios["learning.ppo.log_std_init"] == -1.0].drop(columns="learning.ppo.log_std_init")
    one = rf.sweep_figures(one_key, tmp_path / "one")
    assert [p.name for p in one] == ["sweep_task1_regime-human_share.png"]
    assert all(p.exists() and p.with_suffix(".pdf").exists() for p in two + one)


def test_a_figure_marks_a_difference_exactly_where_its_table_has_a_verdict(ratios, tmp_path, monkeypatch):
    # the figure draws the table's verdict and decides nothing itself: with the verdicts of the table
    # turned around (a CI below 1 called "cannot tell", one containing 1 called "faster"), the hatching
    # and the filled markers follow the verdicts, not the CIs
    sub = ratios[ratios["arm"] == "coadaptive"].copy()
    assert sorted(sub["verdict"]) == ["cannot tell", "cannot tell", "faster", "faster", "slower", "slower"]
    flipped = sub.assign(verdict=sub["verdict"].map({"faster": "cannot tell", "cannot tell": "faster",
                                                     "slower": "slower"}))  # fmt: skip
    seen = _captured(monkeypatch)
    for table, name in ((sub, "as_is"), (flipped, "flipped")):
        rf.ratio_heatmap(
            table, "regime.human_share", "learning.ppo.log_std_init", 1, "coadaptive", tmp_path / name
        )
    for ax, table in zip(seen, (sub, flipped), strict=True):
        hatched = sorted(
            (round(p.get_x() + 0.5), round(p.get_y() + 0.5))
            for p in ax.patches
            if isinstance(p, Rectangle) and p.get_hatch()
        )
        shares, stds = [0.2, 0.5, 0.8], [-1.0, 0.0]
        expected = sorted(
            (shares.index(r["regime.human_share"]), stds.index(r["learning.ppo.log_std_init"]))
            for _, r in table.iterrows()
            if r["verdict"] == "cannot tell"
        )
        assert hatched == expected
    line_seen = _captured(monkeypatch)
    one = flipped[flipped["learning.ppo.log_std_init"] == 0.0]
    rf.ratio_lineplot(one, "regime.human_share", 1, tmp_path / "line_flipped")
    (ax,) = line_seen[-1:]
    markers = [m for m in ax.get_lines() if m.get_marker() == "o"]
    hollow = [m for m in markers if m.get_markerfacecolor() == "white"]
    filled_x = sorted(float(m.get_xdata()[0]) for m in markers if m.get_markerfacecolor() != "white")
    assert len(hollow) == int((one["verdict"] == "cannot tell").sum()) == 1  # share 0.2, CI [0.5, 0.5]
    assert len(filled_x) == 2 and filled_x[0] == pytest.approx(0.5, abs=0.05)  # share 0.5 called faster


def test_a_figure_caption_names_what_the_table_was_made_with(ratios, tmp_path, monkeypatch):
    seen = _captured(monkeypatch)
    caption = "rule: decoupled; endpoint: episodes_to_sustained_success"
    rf.sweep_figures(ratios, tmp_path / "c", caption=caption)
    assert seen and all(caption in ax.get_title() for ax in seen)


def test_a_caption_line_longer_than_the_figure_is_wrapped_not_cut(ratios, tmp_path, monkeypatch):
    seen = _captured(monkeypatch)
    rules = ", ".join(f"coadaptive_arm_{i}: decoupled" for i in range(8))
    caption = f"endpoint: episodes_to_sustained_success\nimportance rule: {rules}"
    rf.sweep_figures(ratios, tmp_path / "c", caption=caption)
    for ax in seen:
        title = ax.get_title()
        rule_lines = [line for line in title.splitlines() if "arm_" in line]
        assert len(rule_lines) >= 2 and all(len(line) <= rf.TITLE_WIDTH for line in rule_lines)
        assert " ".join(title.split()).endswith(" ".join(caption.split()))  # every word kept, in order


def test_an_undefined_ratio_at_the_outer_cells_is_drawn_inside_the_axes(frame_of, tmp_path, monkeypatch):
    seen = _captured(monkeypatch)
    never = [None] * 10  # neither arm reaches its median: the ratio is undefined, drawn as "?"
    cells = [
        frame_of({"ppo_only": never, "coadaptive": never}).assign(cell=i, **{"regime.human_share": share})
        for i, share in enumerate((0.3, 0.5, 0.8))
    ]
    sub = ratio_to_reference(pd.concat(cells, ignore_index=True), 40, n_boot=50)
    rf.ratio_lineplot(sub, "regime.human_share", 1, tmp_path / "l")
    (ax,) = seen
    left, right = ax.get_xlim()
    marks = [t.get_position()[0] for t in ax.texts if t.get_text() == "?"]
    assert len(marks) == 3 and all(left < x < right for x in marks)


def test_a_table_without_verdicts_is_refused_in_one_line(ratios, tmp_path):
    with pytest.raises(AnalysisError, match="no column 'verdict'"):
        rf.ratio_lineplot(ratios.drop(columns="verdict"), "regime.human_share", 1, tmp_path / "x")
    with pytest.raises(AnalysisError, match="unknown verdict 'maybe'"):
        rf.ratio_lineplot(ratios.assign(verdict="maybe"), "regime.human_share", 1, tmp_path / "x")
