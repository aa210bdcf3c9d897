"""The options several commands share: ``--ray``'s address is checked before anything is written."""

from __future__ import annotations

import socket
import time
from pathlib import Path

import pytest
import typer

from coadapt_study.cli.app import main
from coadapt_study.cli.common import check_ray_address, run_or_exit


def _closed_port() -> int:
    """A local port nothing listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--cohort", "2", "--out", "{out}"],
        ["compare", "--task", "1", "--arms", "ppo_only", "--units", "1", "--cap", "20", "--out", "{out}"],
        ["power", "--pool", "2", "--n", "2", "--out", "{out}"],
        [
            "sweep",
            "--grid",
            "learning.ppo.gamma=0.9,0.99",
            "--task",
            "1",
            "--arms",
            "ppo_only",
            "--units",
            "1",
            "--cap",
            "20",
            "--out",
            "{out}",
        ],
    ],
    ids=lambda a: a[0],
)
def test_an_unreachable_ray_address_is_one_line_and_writes_nothing(capsys, tmp_path: Path, argv) -> None:
    # Ray retried such an address for minutes, after the command had made its output folders
    out = tmp_path / "out"
    address = f"127.0.0.1:{_closed_port()}"
    start = time.monotonic()
    assert main([a.replace("{out}", str(out)) for a in argv] + ["--ray", address]) == 2
    assert time.monotonic() - start < 30
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "'--ray'" in lines[0] and f"no Ray cluster answers at {address}" in lines[0]
    assert not out.exists()


def test_a_listening_address_and_the_addresses_ray_resolves_itself_pass(monkeypatch) -> None:
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:6379")  # a cluster 'auto' finds
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        port = server.getsockname()[1]
        for address in (f"127.0.0.1:{port}", f"ray://127.0.0.1:{port}"):
            assert check_ray_address(address) == address
    for address in (None, "local", "auto"):
        assert check_ray_address(address) == address
    with pytest.raises(typer.BadParameter, match="not HOST:PORT"):
        check_ray_address("127.0.0.1:notaport")


def test_ray_auto_without_a_cluster_on_this_machine_is_one_line_and_writes_nothing(
    capsys, tmp_path: Path, monkeypatch
) -> None:
    # ray.init("auto") failed only after compare had written comparison.json and participants/
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setenv("RAY_TMPDIR", str(tmp_path / "no-ray"))
    out = tmp_path / "out"
    argv = ["compare", "--task", "1", "--arms", "ppo_only", "--units", "1", "--cap", "20", "--out", str(out)]
    assert main([*argv, "--ray", "auto"]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "no Ray cluster runs on this machine" in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_an_os_error_no_writer_caught_is_one_line(capsys) -> None:
    def full_disk() -> None:
        raise OSError(28, "No space left on device", "/tmp/x/jobs.json")

    with pytest.raises(typer.Exit) as info:
        run_or_exit(full_disk)
    assert info.value.exit_code == 2
    assert capsys.readouterr().err == "error: /tmp/x/jobs.json: No space left on device\n"
