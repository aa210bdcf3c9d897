"""The device registry: the ``--device`` kinds collected from the device modules, behind the parser, the
errors, the help and ``coadapt devices --kinds``."""

from __future__ import annotations

import pkgutil
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.errors import DeviceError
from coadapt_study.human import devices
from coadapt_study.human.device_registry import (
    DEVICE_KINDS,
    collect_kinds,
    device_option_help,
    device_table_markdown,
    kind_modules,
    make_device,
    parse_spec,
)
from coadapt_study.human.devices import SHARED_MODULES, DualShockDevice, KeyboardDevice, ScriptedDevice
from coadapt_study.human.devices.kind import DeviceKind
from coadapt_study.human.synthetic import SyntheticParticipant
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.seeds import MAX_COHORT

README = Path(__file__).resolve().parents[2] / "README.md"
DT = 0.02


def test_every_module_of_the_devices_package_is_one_kind_or_a_shared_module() -> None:
    names = {info.name for info in pkgutil.iter_modules(devices.__path__)}
    assert names >= SHARED_MODULES
    for name in sorted(names - SHARED_MODULES):
        module = sys.modules.get(f"coadapt_study.human.devices.{name}")
        assert module is not None, f"{name} was not collected"
        assert isinstance(module.KIND, DeviceKind), name
        assert (module.__doc__ or "").strip(), f"{name} has no docstring for the device page"
    for name in SHARED_MODULES:
        module = __import__(f"coadapt_study.human.devices.{name}", fromlist=["_"])
        assert not hasattr(module, "KIND"), f"shared module {name} declares a KIND"
    assert {m.KIND.name for m in kind_modules()} == {k.name for k in DEVICE_KINDS}
    assert len(DEVICE_KINDS) == len(names - SHARED_MODULES)


def _package(root: Path, name: str, modules: dict[str, str]) -> object:
    """A package ``name`` under ``root`` holding ``modules`` (``{module name: source}``), imported."""
    folder = root / name
    folder.mkdir()
    (folder / "__init__.py").write_text('SHARED_MODULES = frozenset({"helper"})\n', encoding="utf-8")
    for module, source in modules.items():
        (folder / f"{module}.py").write_text(source, encoding="utf-8")
    sys.path.insert(0, str(root))
    try:
        return __import__(name)
    finally:
        sys.path.remove(str(root))


KIND_SOURCE = """
\"\"\"A {name} device.\"\"\"
from coadapt_study.human.devices.kind import Argument, DeviceKind
from coadapt_study.human.devices.scripted import ScriptedDevice
KIND = DeviceKind(name="{name}", grammar="{name}", argument=Argument.NONE, description="d", needs="n",
                  needs_tick=False, factory=lambda a, cfg, t: ScriptedDevice(lambda s: 1.0, 10.0, 0.02))
"""


def test_a_new_device_module_is_collected_in_name_order_and_shared_modules_are_not(tmp_path: Path) -> None:
    package = _package(
        tmp_path,
        "devices_new_kind",
        {
            "zeta": KIND_SOURCE.format(name="zeta"),
            "alpha": KIND_SOURCE.format(name="alpha"),
            "helper": "X = 1\n",
        },
    )
    assert [kind.name for kind in collect_kinds(package)] == ["alpha", "zeta"]
    assert "devices_new_kind.helper" not in sys.modules


def test_a_device_module_without_a_kind_is_refused_by_name(tmp_path: Path) -> None:
    package = _package(tmp_path, "devices_no_kind", {"pedal": '"""A pedal."""\nX = 1\n'})
    with pytest.raises(DeviceError, match=r"devices_no_kind\.pedal declares no KIND"):
        collect_kinds(package)


def test_two_modules_declaring_one_kind_name_are_refused(tmp_path: Path) -> None:
    source = KIND_SOURCE.format(name="same")
    package = _package(tmp_path, "devices_twice", {"one": source, "two": source})
    with pytest.raises(DeviceError, match="declared twice"):
        collect_kinds(package)


def test_the_kinds_are_ordered_by_name() -> None:
    assert [kind.name for kind in DEVICE_KINDS] == sorted(kind.name for kind in DEVICE_KINDS)


def test_the_readme_points_to_the_generated_device_lists_and_copies_no_row() -> None:
    text = README.read_text(encoding="utf-8")
    assert "coadapt devices --kinds" in text and "Reference › Devices" in text
    rows = device_table_markdown().splitlines()[2:]
    assert [row for row in rows if row in text] == []


@pytest.mark.parametrize("command", ["run", "demo"])
def test_every_device_option_help_lists_every_kind(command: str) -> None:
    result = CliRunner().invoke(app, [command, "--help"], env={"COLUMNS": "400", "TERMINAL_WIDTH": "400"})
    assert result.exit_code == 0
    flat = " ".join(result.output.replace("│", " ").split())
    assert " ".join(device_option_help().split()) in flat
    for kind in DEVICE_KINDS:
        assert kind.grammar in flat


def test_devices_kinds_prints_each_spec_and_its_needs() -> None:
    result = CliRunner().invoke(app, ["devices", "--kinds"])
    assert result.exit_code == 0
    for kind in DEVICE_KINDS:
        assert kind.grammar in result.output
    assert result.output.count("needs:") == len(DEVICE_KINDS)


@pytest.mark.parametrize(
    ("spec", "name", "argument"),
    [
        ("ps4", "ps4", ""),
        ("PS4", "ps4", ""),
        ("keyboard", "keyboard", ""),
        ("scripted:C:/forces.csv", "scripted", "C:/forces.csv"),
        ("synthetic", "synthetic", ""),
        ("synthetic:average:7", "synthetic", "average:7"),
        ("synthetic:cohort:3:1", "synthetic:cohort", "3:1"),
        ("Synthetic:Cohort:3:1", "synthetic:cohort", "3:1"),
    ],
)
def test_a_spec_is_its_kind_and_argument(spec: str, name: str, argument: str) -> None:
    kind, arg = parse_spec(spec)
    assert (kind.name, arg) == (name, argument)


BAD_SPECS = ["bogus", "ps4:1", "keyboard:x", "scripted", "scripted:", "synthetic:cohort"]


@pytest.mark.parametrize("spec", BAD_SPECS)
def test_a_bad_spec_is_refused_in_one_line_listing_every_valid_spec(spec: str) -> None:
    with pytest.raises(DeviceError) as info:
        parse_spec(spec)
    message = str(info.value)
    assert repr(spec) in message and "\n" not in message
    for kind in DEVICE_KINDS:
        assert kind.grammar in message


def test_each_kind_builds_its_device(tmp_path: Path) -> None:
    cfg = shipped_protocol().human.device
    script = tmp_path / "forces.csv"
    script.write_text("t_s,force_n\n0,5\n", encoding="utf-8")
    assert isinstance(make_device("ps4", cfg), DualShockDevice)
    assert isinstance(make_device("keyboard", cfg), KeyboardDevice)
    assert isinstance(make_device(f"scripted:{script}", cfg, tick_s=DT), ScriptedDevice)
    average = make_device("synthetic:average:7", cfg, tick_s=DT)
    assert isinstance(average, SyntheticParticipant) and average.name.startswith("synthetic")
    assert isinstance(make_device("synthetic:cohort:3:1", cfg, tick_s=DT), SyntheticParticipant)


@pytest.mark.parametrize("kind", [k for k in DEVICE_KINDS if k.needs_tick], ids=lambda k: k.name)
def test_a_kind_needing_the_tick_is_refused_without_it(kind, tmp_path: Path) -> None:
    example = {"scripted": f"scripted:{tmp_path / 'f.csv'}", "synthetic:cohort": "synthetic:cohort:0:0"}
    with pytest.raises(DeviceError, match="tick_s"):
        make_device(example.get(kind.name, kind.name), shipped_protocol().human.device)


def test_a_cohort_spec_with_bad_numbers_names_the_whole_spec() -> None:
    with pytest.raises(DeviceError, match=r"'synthetic:cohort:x:1'.*SEED:INDEX"):
        make_device("synthetic:cohort:x:1", shipped_protocol().human.device, tick_s=DT)
    with pytest.raises(DeviceError, match=r"'synthetic:cohort:-1:0'.*>= 0"):
        make_device("synthetic:cohort:-1:0", shipped_protocol().human.device, tick_s=DT)


def test_a_cohort_index_past_the_largest_cohort_is_refused_at_once() -> None:
    # drawing INDEX draws every participant before it: 10**11 would never finish
    with pytest.raises(DeviceError, match=rf"'synthetic:cohort:0:{MAX_COHORT}'.*0\.\.{MAX_COHORT - 1}"):
        make_device(f"synthetic:cohort:0:{MAX_COHORT}", shipped_protocol().human.device, tick_s=DT)
    with pytest.raises(DeviceError, match="largest cohort"):
        make_device("synthetic:cohort:0:99999999999", shipped_protocol().human.device, tick_s=DT)
    last = make_device(f"synthetic:cohort:0:{MAX_COHORT - 1}", shipped_protocol().human.device, tick_s=DT)
    assert isinstance(last, SyntheticParticipant)
