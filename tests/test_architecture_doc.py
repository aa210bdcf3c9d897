"""docs/architecture.md is true to the package: its module map lists every module and nothing else, and
its layer table is the real import graph (each package imports only packages of lower layers)."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from coadapt_study.human.devices import SHARED_MODULES
from coadapt_study.human.devices.kind import DeviceKind
from tests.support.imports import PACKAGE, absolute_imports

REPO = Path(__file__).resolve().parents[1]
PAGE = REPO / "docs" / "architecture.md"

#: A row of the layer table: | layer | `unit` | what it decides | `import`, `import` |
_ROW = re.compile(r"^\|\s*(\d+)\s*\|\s*`([^`]+)`\s*\|[^|]*\|([^|]*)\|\s*$")
_MODULE = re.compile(r"`((?:[a-z_]+/)*[A-Za-z_][A-Za-z0-9_]*\.py)`")


def unit_of(path: Path) -> str:
    """The layer table's name of the part of the package ``path`` belongs to: ``sim/`` or ``errors.py``."""
    parts = path.relative_to(PACKAGE).parts
    return f"{parts[0]}/" if len(parts) > 1 else parts[0]


def imported_units(path: Path, units: set[str]) -> set[str]:
    """The other units of the package that ``path`` imports, anywhere in the module (in functions too).

    ``from coadapt_study import __version__`` imports the package root, ``__init__.py``.
    """
    found: set[str] = set()
    for module, imported in absolute_imports(path):
        from_root = module == "coadapt_study" and imported  # from coadapt_study import errors, __version__
        names = [f"coadapt_study.{name}" for name in imported] if from_root else [module]
        for name in names:
            parts = name.split(".")
            if parts[0] != "coadapt_study":
                continue
            if len(parts) == 1:
                found.add("__init__.py")
            elif f"{parts[1]}/" in units:
                found.add(f"{parts[1]}/")
            elif f"{parts[1]}.py" in units:
                found.add(f"{parts[1]}.py")
            else:
                found.add("__init__.py")  # a name the root defines, e.g. __version__
    return found - {unit_of(path)}


def import_graph() -> dict[str, set[str]]:
    """``{unit: the other units its modules import}`` for every unit of the package."""
    files = sorted(PACKAGE.rglob("*.py"))
    units = {unit_of(p) for p in files}
    graph: dict[str, set[str]] = {u: set() for u in units}
    for path in files:
        graph[unit_of(path)] |= imported_units(path, units)
    return graph


def section(text: str, heading: str) -> str:
    """The text of the ``## heading`` section of the page (up to the next ``## `` heading)."""
    start = text.index(f"\n## {heading}")
    end = text.find("\n## ", start + 1)
    return text[start : end if end != -1 else len(text)]


def layer_table(text: str) -> dict[str, tuple[int, set[str]]]:
    """``{unit: (layer, stated imports)}`` from the page's layer table."""
    rows: dict[str, tuple[int, set[str]]] = {}
    for line in section(text, "Layers").splitlines():
        match = _ROW.match(line)
        if match:
            layer, unit, imports = match.groups()
            assert unit not in rows, f"{unit} is in the layer table twice"
            rows[unit] = (int(layer), set(re.findall(r"`([^`]+)`", imports)))
    return rows


def violations(layers: dict[str, int], graph: dict[str, set[str]]) -> list[str]:
    """Every import of a unit from its own layer or a higher one, as ``"a (3) imports b (4)"``."""
    return sorted(
        f"{unit} ({layers[unit]}) imports {other} ({layers[other]})"
        for unit, imported in graph.items()
        for other in imported
        if layers[other] >= layers[unit]
    )


def documented_files() -> set[str]:
    """The module files the tree must list: every ``.py`` except an empty ``__init__.py``."""
    return {
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if p.name != "__init__.py" or p.read_text(encoding="utf-8").strip()
    }


#: Packages whose modules the map lists by a rule, not one by one: ``{rule as the map writes it: folder}``.
#: A module the rule covers is one the map does not name; :func:`breaks_device_rule` says what it must be.
MAP_RULES: dict[str, str] = {"`human/devices/*.py`": "human/devices"}


def breaks_device_rule(path: Path) -> str | None:
    """Why ``human/devices/<name>.py``, not named in the map, breaks its rule (None: it keeps it).

    The rule: such a module is one device kind (it declares ``KIND``, a :class:`DeviceKind`) with a
    docstring (the docs site's device page shows it); the shared modules are named in the map.
    """
    if path.stem in SHARED_MODULES:
        return f"{path.name} is a shared module of human/devices/, so the map names it"
    module = importlib.import_module(f"coadapt_study.human.devices.{path.stem}")
    if not isinstance(getattr(module, "KIND", None), DeviceKind):
        return f"{path.name} declares no KIND (a DeviceKind): name it in the map and in SHARED_MODULES"
    if not (module.__doc__ or "").strip():
        return f"{path.name} has no docstring for the device page"
    return None


def covered_by_rules(page: str, listed: set[str]) -> dict[str, str | None]:
    """``{module: why it breaks its rule, or None}`` for every module a rule of the map covers."""
    covered: dict[str, str | None] = {}
    for rule, folder in MAP_RULES.items():
        assert rule in section(page, "Module map"), f"the module map has no rule {rule}"
        for path in sorted((PACKAGE / folder).glob("*.py")):
            name = str(path.relative_to(PACKAGE))
            if name not in listed and path.name != "__init__.py":
                covered[name] = breaks_device_rule(path)
    return covered


@pytest.fixture(scope="module")
def page() -> str:
    return PAGE.read_text(encoding="utf-8")


def test_the_module_map_lists_every_module_of_the_package(page):
    listed = set(_MODULE.findall(section(page, "Module map")))
    assert sorted(documented_files() - listed - set(covered_by_rules(page, listed))) == []


def test_every_module_a_map_rule_covers_keeps_the_rule(page):
    listed = set(_MODULE.findall(section(page, "Module map")))
    covered = covered_by_rules(page, listed)
    assert covered, "the device rule covers no module"
    assert {name: why for name, why in covered.items() if why} == {}


def test_the_map_names_every_shared_module_of_the_device_package(page):
    listed = set(_MODULE.findall(section(page, "Module map")))
    named = {Path(p).stem for p in listed if p.startswith("human/devices/") and not p.endswith("__init__.py")}
    assert named == set(SHARED_MODULES)


def test_the_device_rule_refuses_a_shared_module_or_one_without_a_kind(monkeypatch):
    devices = PACKAGE / "human" / "devices"
    assert breaks_device_rule(devices / "keyboard.py") is None
    assert "shared module" in (breaks_device_rule(devices / "base.py") or "")
    monkeypatch.setattr(f"{__name__}.SHARED_MODULES", frozenset())
    assert "declares no KIND" in (breaks_device_rule(devices / "base.py") or "")


def test_every_module_the_map_lists_exists(page):
    listed = set(_MODULE.findall(section(page, "Module map")))
    assert sorted(p for p in listed if not (PACKAGE / p).is_file()) == []


def test_the_layer_table_has_every_part_of_the_package_once_and_nothing_else(page):
    assert sorted(layer_table(page)) == sorted(import_graph())


def test_each_package_imports_only_packages_of_lower_layers(page):
    layers = {unit: layer for unit, (layer, _) in layer_table(page).items()}
    assert violations(layers, import_graph()) == []


def test_the_imports_the_table_states_are_the_real_ones(page):
    stated = {unit: imports for unit, (_, imports) in layer_table(page).items()}
    graph = import_graph()
    assert {u: sorted(i) for u, i in stated.items()} == {u: sorted(graph[u]) for u in stated}


def test_the_layer_check_finds_an_upward_import():
    graph = {"protocol/": {"errors.py"}, "errors.py": set(), "learning/": {"protocol/"}}
    assert violations({"errors.py": 0, "protocol/": 1, "learning/": 2}, graph) == []
    assert violations({"errors.py": 0, "protocol/": 2, "learning/": 2}, graph) == [
        "learning/ (2) imports protocol/ (2)"
    ]
    assert violations({"errors.py": 1, "protocol/": 0, "learning/": 2}, graph) == [
        "protocol/ (0) imports errors.py (1)"
    ]


def test_the_real_graph_has_the_rules_the_page_states_in_words():
    graph = import_graph()
    assert "ppo/" not in graph["learning/"] and "learning/" in graph["ppo/"]
    assert not graph["analysis/"] & {"sim/", "control/", "loop/", "ppo/", "study/", "simulate/"}
    assert graph["human/"] <= {"errors.py", "protocol/", "seeds.py"}
