"""A pool worker ends when the process that started its pool is killed; an unguarded one runs on."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coadapt_study.simulate import parent_death
from coadapt_study.simulate.parent_death import die_with_parent

CHILD = """
import multiprocessing as mp, os, sys, time
from concurrent.futures import ProcessPoolExecutor
from coadapt_study.simulate import parent_death
from coadapt_study.simulate.parent_death import die_with_parent

def pools():
    ctx = mp.get_context("spawn")
    guarded = ProcessPoolExecutor(1, mp_context=ctx, initializer=die_with_parent, initargs=(os.getpid(),))
    plain = ProcessPoolExecutor(1, mp_context=ctx)
    return guarded, plain

if __name__ == "__main__":
    guarded, plain = pools()
    pids = [pool.submit(os.getpid).result() for pool in (guarded, plain)]
    for pool in (guarded, plain):
        pool.submit(time.sleep, 120)
    print(*pids, flush=True)
    time.sleep(120)
"""


def _gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(") ")[1].split()[0]
    except (FileNotFoundError, IndexError):
        return True
    return state in ("Z", "X")  # exited (a zombie until its new parent reaps it)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_worker_ends_when_its_parent_is_killed_and_an_unguarded_one_runs_on(tmp_path):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    child = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True, cwd=tmp_path)
    workers: list[int] = []
    try:
        workers[:] = (int(p) for p in child.stdout.readline().split())
        guarded, plain = workers
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=10)
        deadline = time.monotonic() + 15
        while not _gone(guarded) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _gone(guarded)
        assert not _gone(plain)  # what every worker did before: an orphan, still running
    finally:
        for pid in workers:
            if not _gone(pid):
                os.kill(pid, signal.SIGKILL)
        if child.poll() is None:
            child.kill()


class _Libc:
    """A stand-in for libc: records prctl calls (the test process itself must not get a death signal)."""

    def __init__(self, result: int = 0) -> None:
        self.calls: list[tuple] = []
        self.result = result

    def prctl(self, *args: int) -> int:
        self.calls.append(args)
        return self.result


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_death_signal_is_asked_for_and_a_worker_whose_parent_is_gone_ends_at_once(monkeypatch):
    libc, sent = _Libc(), []
    monkeypatch.setattr(parent_death.ctypes, "CDLL", lambda *a, **k: libc)
    monkeypatch.setattr(parent_death.os, "kill", lambda pid, sig: sent.append((pid, sig)))
    die_with_parent(os.getppid())
    assert libc.calls == [(parent_death.PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)] and sent == []
    die_with_parent(os.getppid() + 1)  # re-parented before the call: the parent that started it is gone
    assert sent == [(os.getpid(), signal.SIGTERM)]
    sent.clear()
    libc.result = -1  # prctl refused: nothing else happens
    die_with_parent(os.getppid() + 1)
    assert sent == []
