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
