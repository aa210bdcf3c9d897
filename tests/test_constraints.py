"""The constraints file of tested versions: one copy shipped as package data, its hash in every manifest."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from coadapt_study import constraints
from coadapt_study.recording.readers import read_manifest
from coadapt_study.recording.recorder import ParticipantRecorder

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "coadapt_study" / "data" / "constraints.txt"


def _pins(path: Path) -> dict[str, str]:
    pins = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            req = Requirement(line)
            (spec,) = req.specifier
            assert spec.operator == "==", line
            pins[canonicalize_name(req.name)] = spec.version
    return pins


def test_the_root_constraints_file_is_the_shipped_one():
    assert (REPO / "constraints.txt").resolve() == SHIPPED.resolve()
    assert constraints.constraints_path() is not None
    assert constraints.constraints_path().resolve() == SHIPPED.resolve()


def test_constraints_pin_every_library_exactly_and_not_the_project():
    pins = _pins(SHIPPED)
    assert pins["torch"] == "2.13.0"  # no local "+cpu" tag: it must match the CPU wheel installed first
    assert "pygame-ce" in pins and "pygame" not in pins
    for dist in ("numpy", "numba", "mujoco", "pin", "stable-baselines3", "gymnasium", "pytest"):
        assert dist in pins, dist
    assert "coadapt-study" not in pins


def test_sha256_is_of_the_file_bytes_and_absent_without_a_file(tmp_path, monkeypatch):
    assert constraints.constraints_sha256() == hashlib.sha256(SHIPPED.read_bytes()).hexdigest()
    other = tmp_path / "c.txt"
    other.write_bytes(b"numpy==2.0.0\n")
    assert constraints.constraints_sha256(other) == hashlib.sha256(b"numpy==2.0.0\n").hexdigest()
    monkeypatch.setattr(constraints, "CONSTRAINTS_RESOURCE", ("data", "no-such-file.txt"))
    assert constraints.constraints_path() is None
    assert constraints.constraints_sha256() == constraints.ABSENT == "absent"


def test_every_manifest_records_the_constraints_hash(tmp_path):
    rec = ParticipantRecorder(tmp_path, "P07", 1, "visual")
    rec.create({"protocol_sha256": "abc"})
    manifest = read_manifest(rec.folder)
    assert manifest["constraints_sha256"] == hashlib.sha256(SHIPPED.read_bytes()).hexdigest()


def test_a_built_wheel_ships_the_constraints_file(tmp_path):
    """A non-editable install finds the file: the wheel holds it as package data, byte for byte."""
    pytest.importorskip("setuptools")
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, src / name)
    shutil.copytree(
        REPO / "coadapt_study", src / "coadapt_study", ignore=shutil.ignore_patterns("__pycache__")
    )
    out = tmp_path / "wheels"
    cmd = [
        sys.executable,
        "-m",
        "pip",
        "wheel",
        "-q",
        "--no-deps",
        "--no-build-isolation",
        "-w",
        str(out),
        str(src),
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    (wheel,) = out.glob("coadapt_study-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        assert zf.read("coadapt_study/data/constraints.txt") == SHIPPED.read_bytes()
