"""The compiled kernels are cached on disk where a fresh process can write, and load from there next time.

A read-only package folder is made real with a read-only bind mount in a private mount namespace
(``unshare -m``; as root, file modes alone would not stop the writes); where that is not permitted the
tests are skipped.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from coadapt_study.control.kernel import tick as kn

PACKAGE_ROOT = Path(kn.__file__).resolve().parents[3]  # the folder holding ``coadapt_study``
KERNELS_DIR = Path(kn.__file__).resolve().parent

PROBE = """
import json, warnings
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    from coadapt_study.control.kernel import tick as kn
    from coadapt_study.control.kernel.reference import smoothstep
smoothstep(0.3)
stats = smoothstep.stats
print(json.dumps({
    "cache_dir": kn.kernel_cache_dir(),
    "hits": sum(stats.cache_hits.values()),
    "misses": sum(stats.cache_misses.values()),
    "warnings": [str(w.message) for w in caught if "kernel cache" in str(w.message)],
}))
"""


def _read_only_mounts_work(tmp_path: Path) -> bool:
    if shutil.which("unshare") is None or shutil.which("mount") is None:
        return False
    probe = tmp_path / "ro-probe"
    probe.mkdir()
    cmd = f"mount --bind -o ro {probe} {probe} && ! touch {probe}/x 2>/dev/null"
    return subprocess.run(["unshare", "-m", "sh", "-c", cmd], capture_output=True).returncode == 0


def _probe(read_only: list[Path], env_extra: dict[str, str]) -> dict:
    """Run PROBE in a fresh process that sees the folders ``read_only`` mounted read-only."""
    mounts = " && ".join(f"mount --bind -o ro {shlex.quote(str(p))} {shlex.quote(str(p))}" for p in read_only)
    run = f"{mounts} && exec {shlex.quote(sys.executable)} -c {shlex.quote(PROBE)}"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = os.pathsep.join([str(PACKAGE_ROOT), env.get("PYTHONPATH", "")])
    env.update(env_extra)
    res = subprocess.run(
        ["unshare", "-m", "sh", "-c", run], capture_output=True, text=True, env=env, timeout=300
    )
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.fixture
def read_only_ok(tmp_path: Path) -> None:
    if not _read_only_mounts_work(tmp_path):
        pytest.skip("read-only bind mounts (unshare -m) are not permitted here")


def test_read_only_package_caches_in_the_user_cache_folder_and_loads_from_it(tmp_path, read_only_ok):
    xdg = tmp_path / "xdg-cache"
    xdg.mkdir()
    first = _probe([KERNELS_DIR], {"XDG_CACHE_HOME": str(xdg)})
    assert first["cache_dir"] is not None and Path(first["cache_dir"]).is_relative_to(xdg / "numba")
    assert first["misses"] == 1 and first["hits"] == 0  # compiled, and saved there
    assert any(Path(first["cache_dir"]).glob("reference.smoothstep-*.nbi"))
    second = _probe([KERNELS_DIR], {"XDG_CACHE_HOME": str(xdg)})
    assert second["cache_dir"] == first["cache_dir"]
    assert second["hits"] == 1 and second["misses"] == 0  # a fresh process loads instead of compiling
    assert first["warnings"] == [] and second["warnings"] == []


def test_nowhere_writable_compiles_with_a_warning_instead_of_failing(tmp_path, read_only_ok):
    xdg = tmp_path / "xdg-cache"
    xdg.mkdir()
    out = _probe([KERNELS_DIR, xdg], {"XDG_CACHE_HOME": str(xdg)})
    assert out["cache_dir"] is None
    assert out["hits"] == 0 and out["misses"] == 1  # no cache: compiled in the process
    assert len(out["warnings"]) == 1 and "NUMBA_CACHE_DIR" in out["warnings"][0]
