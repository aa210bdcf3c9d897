"""The package's import direction: each package imports only the packages below it."""

from __future__ import annotations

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
