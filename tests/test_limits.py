"""Limits the whole package keeps: module size, no formatter escapes but aligned tables, and the
stable-baselines3 private names it reaches, derived from the code and from the installed SB3 itself."""

from __future__ import annotations

import ast
import collections
import importlib
import re
from collections.abc import Iterator
from pathlib import Path

import gymnasium
import pytest
import stable_baselines3

from coadapt_study.ppo.algorithm import TESTED_SB3_VERSION
from tests.support.imports import PACKAGE

REPO = PACKAGE.parent

#: The most lines a module of the package may have (after ``ruff format``).
MAX_MODULE_LINES = 500

#: The only modules that may reach SB3's private names: the owned copy of its rollout and update.
OWNED_SB3_COPY = {"ppo/algorithm/rollout.py", "ppo/algorithm/update.py", "ppo/algorithm/model.py"}


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _rel(path: Path) -> str:
    return str(path.relative_to(PACKAGE))


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


# --- size and formatting -------------------------------------------------------------------------------


def test_no_module_of_the_package_is_over_the_line_limit() -> None:
    lengths = {_rel(p): len(p.read_text(encoding="utf-8").splitlines()) for p in _modules()}
    over = {name: n for name, n in lengths.items() if n > MAX_MODULE_LINES}
    assert over == {}, f"modules over {MAX_MODULE_LINES} lines (split them by job): {over}"


_FMT = re.compile(r"#\s*fmt:\s*(skip|off|on)\b")


def fmt_directives(text: str) -> list[tuple[int, str]]:
    """``(line number, "skip" | "off" | "on")`` for every formatter directive in comments of ``text``."""
    return [(i, m[1]) for i, line in enumerate(text.splitlines(), 1) for m in _FMT.finditer(line)]


def unbalanced_fmt_regions(directives: list[tuple[int, str]]) -> list[str]:
    """The ``# fmt: off`` that no ``# fmt: on`` closes, and each ``# fmt: on`` that closes nothing."""
    problems: list[str] = []
    open_at: int | None = None
    for line, kind in directives:
        if kind == "off":
            if open_at is not None:
                problems.append(f"line {line}: fmt: off inside the region opened at line {open_at}")
            open_at = line
        elif kind == "on":
            if open_at is None:
                problems.append(f"line {line}: fmt: on closes nothing")
            open_at = None
    if open_at is not None:
        problems.append(f"line {open_at}: fmt: off never closed (the rest of the file goes unformatted)")
    return problems


def test_no_module_escapes_the_formatter_line_by_line() -> None:
    """``# fmt: skip`` is how lines get squeezed; a table clearer aligned is wrapped in off/on instead."""
    skipped = {
        _rel(p): [line for line, kind in fmt_directives(p.read_text(encoding="utf-8")) if kind == "skip"]
        for p in _modules()
    }
    holding = {name: lines for name, lines in skipped.items() if lines}
    assert holding == {}, (
        f"'# fmt: skip' lines (format them, or wrap an aligned table in fmt: off/on): {holding}"
    )


def test_every_unformatted_region_is_closed() -> None:
    problems = {
        _rel(p): found
        for p in _modules()
        if (found := unbalanced_fmt_regions(fmt_directives(p.read_text(encoding="utf-8"))))
    }
    assert problems == {}


def test_the_formatting_checks_find_what_they_look_for() -> None:
    text = "x = 1  # fmt: skip\n# fmt: off\nT = (1,  2)\n# fmt: on\n# fmt: off\n"
    assert fmt_directives(text) == [(1, "skip"), (2, "off"), (4, "on"), (5, "off")]
    assert unbalanced_fmt_regions(fmt_directives(text)) == [
        "line 5: fmt: off never closed (the rest of the file goes unformatted)"
    ]
    assert unbalanced_fmt_regions([(1, "on")]) == ["line 1: fmt: on closes nothing"]
    assert unbalanced_fmt_regions([(1, "off"), (3, "on")]) == []


# --- SB3's private names ----------------------------------------------------------------------------------


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _on_self(node: ast.Attribute) -> bool:
    return isinstance(node.value, ast.Name) and node.value.id in {"self", "cls"}


def private_names_defined(files: list[Path]) -> set[str]:
    """Every ``_name`` the code in ``files`` defines: functions, methods, classes, names it assigns, and
    attributes it assigns on ``self`` or ``cls`` (an assignment on another object, ``model._last_obs = ...``,
    writes that object's attribute: it defines nothing)."""
    found: set[str] = set()
    for path in files:
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                name = node.name
            elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store) and _on_self(node):
                name = node.attr
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                name = node.id
            else:
                continue
            if _private(name):
                found.add(name)
    return found


def sb3_private_names() -> set[str]:
    """Every ``_name`` the installed stable-baselines3 defines, read from its own source."""
    return private_names_defined(sorted(Path(stable_baselines3.__file__).parent.rglob("*.py")))


def _sb3_imports(tree: ast.Module) -> dict[str, object]:
    """``{local name: the stable-baselines3 object}`` for every name the module imports from SB3."""
    found: dict[str, object] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "stable_baselines3":
            module = importlib.import_module(node.module or "")
            for alias in node.names:
                found[alias.asname or alias.name] = getattr(module, alias.name)
    return found


def _sb3_classes(tree: ast.Module) -> set[str]:
    """Names the module binds to stable-baselines3 classes: imported from it, or subclassing one."""
    names = {name for name, obj in _sb3_imports(tree).items() if isinstance(obj, type)}
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and any(
            isinstance(b, ast.Name) and b.id in names for b in node.bases
        ):
            names.add(node.name)
    return names


def implements_sb3_interface(tree: ast.Module, cls: ast.ClassDef, name: str) -> bool:
    """Whether the method ``name`` of ``cls`` implements one SB3 declares abstract on its imported base
    (``BaseCallback._on_step``): SB3's way of asking to be subclassed, not a reach into its internals."""
    imported = _sb3_imports(tree)
    bases = [imported[b.id] for b in cls.bases if isinstance(b, ast.Name) and b.id in imported]
    declared = [getattr(base, name) for base in bases if hasattr(base, name)]
    return bool(declared) and all(getattr(m, "__isabstractmethod__", False) for m in declared)


def _classes_with_methods(
    tree: ast.Module,
) -> Iterator[tuple[ast.ClassDef, ast.FunctionDef | ast.AsyncFunctionDef]]:
    for cls in ast.walk(tree):
        if isinstance(cls, ast.ClassDef):
            for item in cls.body:
                if isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef):
                    yield cls, item


def sb3_privates_reached(path: Path, sb3: set[str]) -> set[str]:
    """The SB3 private names the module ``path`` reaches: read or written on SB3 objects, overridden in
    a subclass of an SB3 class, or imported from SB3.

    On ``self`` (or ``cls``) the enclosing class decides: a subclass of an SB3 class reaches SB3's names,
    any other class its own. On any other object every name SB3 defines counts, also one the package
    defines too: a collision then shows up instead of hiding a reach.
    """
    tree = _tree(path)
    sb3_classes = _sb3_classes(tree)
    found: set[str] = set()
    own_self: set[int] = set()  # ids of self/cls attribute nodes inside classes that are not SB3's
    for cls, method in _classes_with_methods(tree):
        subclasses_sb3 = any(isinstance(b, ast.Name) and b.id in sb3_classes for b in cls.bases)
        if subclasses_sb3 and method.name in sb3 and not implements_sb3_interface(tree, cls, method.name):
            found.add(method.name)  # an override of an SB3 private hook
        receivers = {a.arg for a in method.args.args[:1]}  # self or cls
        for node in ast.walk(method):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in receivers
            ):
                if subclasses_sb3 and node.attr in sb3:
                    found.add(node.attr)
                own_self.add(id(node))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "stable_baselines3":
            found |= {alias.name for alias in node.names if _private(alias.name)}
        elif isinstance(node, ast.Attribute) and id(node) not in own_self and node.attr in sb3:
            found.add(node.attr)
    return found


#: ``_``-names of libraries other than SB3 that the package reads, with an object that must have each:
#: gymnasium's ``Env._np_random`` (whether the env has drawn its generator yet, when checkpointing) and
#: the namedtuple API.
OTHER_LIBRARIES = {
    "_np_random": gymnasium.Env,
    "_fields": collections.namedtuple("Probe", "a"),
    "_asdict": collections.namedtuple("Probe", "a"),
}


@pytest.fixture(scope="module")
def sb3() -> set[str]:
    return sb3_private_names()


@pytest.fixture(scope="module")
def reached(sb3: set[str]) -> dict[str, set[str]]:
    """``{module: the SB3 private names it reaches}`` for every module that reaches one."""
    found = {_rel(p): sb3_privates_reached(p, sb3) for p in _modules()}
    return {name: names for name, names in found.items() if names}


def test_the_pinned_sb3_is_the_installed_one() -> None:
    assert stable_baselines3.__version__ == TESTED_SB3_VERSION
    pins = re.findall(r"^stable[-_]baselines3==(\S+)$", (REPO / "constraints.txt").read_text(), flags=re.M)
    assert pins == [TESTED_SB3_VERSION]


def test_only_the_owned_ppo_copy_reaches_sb3_private_names(reached: dict[str, set[str]]) -> None:
    assert set(reached) == OWNED_SB3_COPY, reached


def unknown_private_reads(files: list[Path], sb3: set[str]) -> list[str]:
    """The ``_names`` read in ``files`` that neither ``files`` themselves, SB3 nor :data:`OTHER_LIBRARIES`
    define: privates of something that may be gone (an SB3 upgrade that dropped one leaves it here)."""
    read = {
        node.attr
        for p in files
        for node in ast.walk(_tree(p))
        if isinstance(node, ast.Attribute) and _private(node.attr)
    }
    return sorted(read - private_names_defined(files) - sb3 - set(OTHER_LIBRARIES))


def test_every_private_name_the_package_reads_exists_where_it_comes_from(sb3: set[str]) -> None:
    assert unknown_private_reads(_modules(), sb3) == []
    assert all(hasattr(owner, name) for name, owner in OTHER_LIBRARIES.items())


def test_a_private_name_nothing_defines_is_found(tmp_path: Path, sb3: set[str]) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text(
        "class Ours:\n"
        "    def go(self, model):\n"
        "        self._mine = model._n_updates\n"
        "        model._last_obs = None\n"
        "        return self._mine, model._no_such_private, model._last_obs\n",
        encoding="utf-8",
    )
    assert unknown_private_reads([probe], sb3) == ["_no_such_private"]
    assert "_last_obs" not in private_names_defined([probe])  # written on another object: not a definition


def test_the_architecture_page_names_exactly_the_sb3_privates_reached(reached: dict[str, set[str]]) -> None:
    page = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    bullet = page[page.index("- The SB3 privates it reads or writes:") :].split("\n- ", 1)[0]
    named = {name for name in re.findall(r"`(_\w+)`", bullet) if _private(name)}
    assert named == set().union(*reached.values())


def test_the_derivation_finds_reads_overrides_and_imports(tmp_path: Path, sb3: set[str]) -> None:
    """Checked on a module written here: each way of reaching SB3 is found, a class's own names are not."""
    probe = tmp_path / "probe.py"
    probe.write_text(
        "from stable_baselines3 import PPO\n"
        "from stable_baselines3.common.callbacks import BaseCallback\n"
        "from stable_baselines3.common.vec_env import DummyVecEnv\n"
        "class Ours(PPO):\n"
        "    def _excluded_save_params(self):\n"
        "        return self._last_obs, self._mine\n"
        "class Hook(BaseCallback):\n"
        "    def _on_step(self):\n"
        "        return True\n"
        "class Env(DummyVecEnv):\n"
        "    def step_wait(self):\n"
        "        self._save_obs(0, None)\n"
        "class Unrelated:\n"
        "    def go(self):\n"
        "        return self._last_obs\n"
        "def update(model):\n"
        "    model._n_updates += 1\n",
        encoding="utf-8",
    )
    found = sb3_privates_reached(probe, sb3)
    assert found == {"_excluded_save_params", "_last_obs", "_save_obs", "_n_updates"}
