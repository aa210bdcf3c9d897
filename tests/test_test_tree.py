"""The test tree itself: shared test doubles are defined once, and tests/ mirrors the package's folders."""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent
PACKAGE = TESTS.parent / "coadapt_study"

#: Test doubles, test data and fixtures that many modules use: each must have exactly one definition under
#: tests/ and the package's test helpers (coadapt_study/testing/).
SHARED_HELPERS = (
    "FakeClock",
    "FakeDisplay",
    "FakePlant",
    "ListDevice",
    "virtual_pad",
    "pygame_events",
    "write_short_protocol",
    "write_scripted_device",
    "questionnaire_answers",
    "free_port",
    "generate_cohort",
    "filled_step",
    "filled_episode_row",
)
#: The package's test helpers, shared by the tests and the benchmarks.
TESTING = PACKAGE / "testing"

#: Test modules allowed at the top level of tests/, each with what it tests: a top-level module of the
#: package, or the package (or the test tree) as a whole; anything else belongs in a package's folder.
TOP_LEVEL_MODULES = {
    "test_architecture_doc.py": "docs/architecture.md against the whole package",
    "test_arms.py": "coadapt_study/arms.py",
    "test_constraints.py": "coadapt_study/constraints.py",
    "test_errors.py": "coadapt_study/errors.py",
    "test_layers.py": "the import direction between all packages",
    "test_limits.py": "the limits every module keeps: size, formatting, the SB3 private names it reaches",
    "test_reward_terms.py": "coadapt_study/reward_terms.py",
    "test_test_tree.py": "the test tree",
}

#: Folders of tests/ that hold helpers, not the tests of a package.
SUPPORT_FOLDERS = {"support"}


def _python_files() -> list[Path]:
    return [p for p in TESTS.rglob("*.py") if "__pycache__" not in p.parts]


def _definitions(path: Path) -> list[str]:
    """Names of the classes and functions ``path`` defines, at any depth."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    kinds = (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)
    return [node.name for node in ast.walk(tree) if isinstance(node, kinds)]


def _packages() -> list[Path]:
    """Each package of coadapt_study (a folder with an ``__init__.py``), relative to the package root."""
    return sorted(p.parent.relative_to(PACKAGE) for p in PACKAGE.rglob("__init__.py") if p.parent != PACKAGE)


def _test_folders() -> list[Path]:
    """Each folder under tests/ holding test modules, relative to tests/ (tests/ itself excluded)."""
    return sorted({p.parent.relative_to(TESTS) for p in TESTS.rglob("test_*.py") if p.parent != TESTS})


def test_each_shared_helper_is_defined_exactly_once() -> None:
    where: dict[str, list[str]] = {name: [] for name in SHARED_HELPERS}
    for path in [*_python_files(), *TESTING.glob("*.py")]:
        for name in _definitions(path):
            if name in where:
                where[name].append(str(path.relative_to(TESTS.parent)))
    wrong = {name: paths for name, paths in where.items() if len(paths) != 1}
    assert wrong == {}, f"shared test helpers defined other than once: {wrong}"


def test_top_level_test_modules_are_only_the_allowed_ones() -> None:
    found = sorted(p.name for p in TESTS.glob("test_*.py"))
    assert found == sorted(TOP_LEVEL_MODULES), "move package tests to tests/<package>/"
    for target in TOP_LEVEL_MODULES.values():
        if target.startswith("coadapt_study/"):
            assert (TESTS.parent / target).is_file(), target


def test_each_package_has_its_tests_folder() -> None:
    missing = [str(p) for p in _packages() if not any((TESTS / p).glob("test_*.py"))]
    assert missing == [], f"packages of coadapt_study without tests in tests/<package>/: {missing}"


def test_each_tests_folder_mirrors_a_package_and_is_a_python_package() -> None:
    packages = set(_packages())
    strays = [str(f) for f in _test_folders() if f not in packages and f.parts[0] not in SUPPORT_FOLDERS]
    assert strays == [], f"test folders with no package of that name in coadapt_study/: {strays}"
    # an __init__.py in every folder keeps modules of the same basename in different folders apart
    folders = {p.parent for p in _python_files()}
    without_init = sorted(str(f.relative_to(TESTS)) for f in folders if not (f / "__init__.py").is_file())
    assert without_init == [], f"test folders without __init__.py: {without_init}"
