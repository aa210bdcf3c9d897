"""The kernels' packed layouts: each list packs without gaps, and the compiled code slices it as listed."""

from __future__ import annotations

import hashlib
import itertools
import re
from pathlib import Path
from types import ModuleType

import pytest

from coadapt_study.control.kernel import layouts as kl
from coadapt_study.control.kernel import reference as kernel_reference
from coadapt_study.control.kernel import tick as kernels

KERNEL = Path(kl.__file__).parent
#: The modules holding compiled code that reads the layouts.
KERNEL_MODULES = (kernels, kernel_reference)
ALL_REGIONS = {name: size for regions in kl.LAYOUTS.values() for name, size in regions}


def _size(token: str, source: str) -> int:
    """A size written in a slice: a number, a layout total such as ``N_REF``, or a local of the kernel
    assigned once from a number (``n = 7``, the joints)."""
    if token.isdigit():
        return int(token)
    if token.isupper():
        return getattr(kl, token)
    values = set(re.findall(rf"^\s+{token} = (\d+)$", source, flags=re.M))
    assert len(values) == 1, f"{token}: not a local assigned once from a number"
    return int(values.pop())


@pytest.mark.parametrize("name", sorted(kl.LAYOUTS))
def test_each_layout_packs_its_list_from_zero_without_gaps(name: str) -> None:
    regions = kl.LAYOUTS[name]
    offsets = [getattr(kl, region) for region, _ in regions]
    assert offsets[0] == 0
    for (offset, (_, size)), following in itertools.pairwise(zip(offsets, regions, strict=True)):
        assert following[0] == offset + size  # the next region starts where this one ends
    total = offsets[-1] + regions[-1][1]
    assert total == sum(size for _, size in regions)
    assert all(isinstance(o, int) and not isinstance(o, bool) for o in offsets)  # plain ints for numba


def test_the_nested_layouts_fill_their_regions() -> None:
    sizes = dict(kl.CONFIG)
    assert sizes["C_PARAMS"] == kl.N_PARAMS and sizes["C_TRAJ"] == kl.N_TRAJ
    assert dict(kl.OUTPUT)["O_REF"] == kl.N_REF


def test_region_names_are_unique_across_layouts() -> None:
    names = [name for regions in kl.LAYOUTS.values() for name, _ in regions]
    assert len(names) == len(set(names))


def test_the_compiled_code_slices_every_region_with_its_listed_size() -> None:
    checked = 0
    for module in KERNEL_MODULES:
        source = Path(module.__file__).read_text(encoding="utf-8")
        for start, again, size in re.findall(r"\[([A-Z][A-Z0-9_]*) : ([A-Z][A-Z0-9_]*) \+ (\w+)\]", source):
            assert start == again, f"{start}: a slice starting at one region and ending at another"
            listed = ALL_REGIONS[start]
            assert _size(size, source) == listed, f"{start}: sliced with {size}, listed with {listed}"
            checked += 1
    assert checked >= len(kl.WORKSPACE), "fewer layout slices found than workspace regions"


@pytest.mark.parametrize("module", KERNEL_MODULES, ids=lambda m: m.__name__.rsplit(".", 1)[-1])
def test_an_index_into_a_region_stays_inside_it(module: ModuleType) -> None:
    source = Path(module.__file__).read_text(encoding="utf-8")
    indexed = re.findall(r"\[([A-Z][A-Z0-9_]*) \+ (\d+)(?: \* \w+)?(?: \+ \w+)?\]", source)
    assert indexed
    for region, k in indexed:
        size = ALL_REGIONS.get(region, 1)
        if size > 1:
            assert int(k) < size, f"{region} + {k} is outside its {size} entries"


@pytest.mark.parametrize("module", KERNEL_MODULES, ids=lambda m: m.__name__.rsplit(".", 1)[-1])
def test_a_kernel_module_records_the_digest_of_what_it_compiles_in(module: ModuleType) -> None:
    """numba's cache tracks one source file per function: a change to a module compiled into another must
    change that one too, or a stale cache keeps the old code (and the old layout offsets)."""
    source = Path(module.__file__).read_text(encoding="utf-8")
    imported = set(
        re.findall(r"^from coadapt_study\.control\.kernel\.(?!jit\b)(\w+) import", source, flags=re.M)
    )
    assert {f"{name}.py" for name in imported} == set(module.COMPILED_IN)
    for name, recorded in module.COMPILED_IN.items():
        actual = hashlib.sha256((KERNEL / name).read_bytes()).hexdigest()
        assert recorded == actual, f"{module.__name__}.COMPILED_IN[{name!r}]: update it to {actual}"
