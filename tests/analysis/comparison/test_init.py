"""The package's API is importable by name, lazily, and never pulls in the simulator."""

from __future__ import annotations

import subprocess
import sys

import coadapt_study.analysis.comparison as comparison


def test_every_name_of_the_api_resolves_to_what_it_names():
    for name in comparison.__all__:
        value = getattr(comparison, name)
        assert callable(value) if name.islower() else isinstance(value, tuple), name
    # a submodule imported on the way must not shadow the function of the same package
    import coadapt_study.analysis.comparison.km_curves  # noqa: F401

    assert callable(comparison.km_figure)


def test_checking_a_table_loads_neither_lifelines_nor_the_simulator():
    code = (
        "import sys\n"
        "import coadapt_study.analysis.comparison.runs\n"
        "light = [m for m in ('lifelines', 'matplotlib') if m in sys.modules]\n"
        "from coadapt_study.analysis.comparison import comparison_stats, km_figure, sweep_figures\n"
        "heavy = ('mujoco', 'pinocchio', 'torch', 'stable_baselines3', 'pygame')\n"
        "print(light, [m for m in heavy if m in sys.modules], 'lifelines' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[] [] True"
