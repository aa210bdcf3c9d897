"""The arm table (coadapt_study/arms.py): its records, ``--arms``, and that no other module names an arm."""

from __future__ import annotations

import re
import typing
from pathlib import Path

import pydantic
import pytest

from coadapt_study.arms import (
    ARM_SPECS,
    ARMS,
    BASELINE_ARM,
    REFERENCE_ARM,
    SHIPPED_MAP_ARMS,
    ArmSpec,
    arm_names_help,
    arms_example,
    check_arms,
    parse_arms,
)
from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.schema import Protocol

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "coadapt_study"


def test_arms_option_parses_names_all_and_none_in_table_order_and_rejects_unknown_ones():
    assert parse_arms("all") == tuple(ARMS) and parse_arms("none") == ()
    assert parse_arms("dapg, ppo_only,dapg") == ("ppo_only", "dapg")
    with pytest.raises(ProtocolError, match=r"bogus.*valid: ppo_only"):
        parse_arms("ppo_only,bogus")
    for empty in ("", " , "):
        with pytest.raises(ProtocolError, match=r"names no arm; valid: ppo_only"):
            parse_arms(empty)
    assert all(f"{a.name}: {a.summary}" in arm_names_help() for a in ARM_SPECS)


def test_a_callers_arm_names_are_checked_by_the_same_rule_as_the_command_lines():
    assert check_arms(["disturbance", "ppo_only"]) == ("ppo_only", "disturbance")
    with pytest.raises(
        ProtocolError, match=r"^--arms: unknown arm\(s\) bogus; valid: ppo_only, .*, all, none$"
    ):
        check_arms(["bogus"])


def test_one_record_is_the_reference_and_one_is_what_a_baseline_run_is():
    assert [a.name for a in ARM_SPECS if a.reference] == [REFERENCE_ARM]
    assert [a.name for a in ARM_SPECS if a.from_baseline] == [BASELINE_ARM]
    baseline = ARMS[BASELINE_ARM]  # a baseline run is PPO alone: nobody pushes, nothing else is learnt
    assert (baseline.pusher, baseline.store_executed, baseline.demonstrations) == ("none", False, "none")
    assert len(ARMS) == len(ARM_SPECS)  # names are unique


def test_the_shipped_maps_arms_are_the_ones_the_sweeps_page_ran():
    page = (ROOT / "docs" / "sweeps.md").read_text(encoding="utf-8")
    ran = {frozenset(a.split(",")) for a in re.findall(r"--arms (\S+)", page)}  # a command's order is its own
    assert ran == {frozenset(arms_example().split(","))} == {frozenset(SHIPPED_MAP_ARMS)}


def _other_vocabulary() -> set[str]:
    """Words an arm's name may share with other things: the values of the table's own fields (the
    ``dapg`` demonstration term) and the protocol's field names (its ``coadaptive`` section)."""
    words = set()
    for field in ("pusher", "importance", "demonstrations"):
        words |= set(typing.get_args(typing.get_type_hints(ArmSpec)[field]))
    models, seen = [Protocol], set()
    while models:
        model = models.pop()
        seen.add(model)
        for name, info in model.model_fields.items():
            words.add(name)
            for arg in (info.annotation, *typing.get_args(info.annotation)):
                if isinstance(arg, type) and issubclass(arg, pydantic.BaseModel) and arg not in seen:
                    models.append(arg)
    return words


def test_no_module_outside_the_arm_table_spells_an_arm_name():
    shared = _other_vocabulary()
    names = [a.name for a in ARM_SPECS if a.name not in shared]
    assert REFERENCE_ARM in names and "disturbance" in names  # the check has teeth
    pattern = re.compile(r"(?<![\w./])(" + "|".join(map(re.escape, names)) + r")(?![\w/])")
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == PACKAGE / "arms.py":
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            found += [f"{path.relative_to(ROOT)}:{number}: {m}" for m in pattern.findall(line)]
    assert found == []
