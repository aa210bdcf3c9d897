"""The package's import direction: each package imports only the packages below it."""

from __future__ import annotations

import ast

from tests.support.imports import PACKAGE, absolute_imports


def imported_packages(package: str) -> dict[str, set[str]]:
    """For each module of ``coadapt_study.<package>``: the ``coadapt_study`` subpackages it imports."""
    found: dict[str, set[str]] = {}
    for path in sorted((PACKAGE / package).rglob("*.py")):
        names = {
            parts[1]
            for module, _ in absolute_imports(path)
            if (parts := module.split("."))[0] == "coadapt_study" and len(parts) > 1
        }
        found[str(path.relative_to(PACKAGE))] = names
    return found


def test_the_rl_problem_never_imports_the_ppo_machinery():
    offenders = {m: n for m, n in imported_packages("learning").items() if "ppo" in n}
    assert offenders == {}
    assert any("learning" in n for n in imported_packages("ppo").values())  # the other way round: yes


def test_the_export_reads_recorded_files_and_builds_only_the_env():
    allowed = {"errors", "export", "learning", "recording"}
    offenders = {m: n - allowed for m, n in imported_packages("export").items() if n - allowed}
    assert offenders == {}


#: stable-baselines3's private attributes and methods the owned PPO path reaches (ppo/algorithm/).
SB3_PRIVATES = {
    "_current_progress_remaining", "_excluded_save_params", "_last_episode_starts", "_last_obs",
    "_n_updates", "_update_info_buffer", "_update_learning_rate", "_setup_model", "_setup_learn",
    "_dump_logs", "_episode_num", "_last_original_obs", "_num_timesteps_at_start", "_logger",
}  # fmt: skip


def test_only_the_owned_ppo_package_touches_sb3_private_attributes():
    touching = set()
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        if any(isinstance(n, ast.Attribute) and n.attr in SB3_PRIVATES for n in ast.walk(tree)):
            touching.add(str(path.relative_to(PACKAGE)))
    owned = {"ppo/algorithm/rollout.py", "ppo/algorithm/update.py", "ppo/algorithm/model.py"}
    assert touching == owned
