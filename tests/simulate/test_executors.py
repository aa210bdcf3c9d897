"""The local executor keeps one pool of workers for every run until it is shut down, and a pool that a
dead worker broke is replaced."""

from __future__ import annotations

import os
import signal
from dataclasses import dataclass

from coadapt_study.simulate.executors import LocalExecutor
from coadapt_study.simulate.jobs import JobResult


@dataclass(frozen=True)
class _Job:
    name: str


def _pid(job: _Job) -> JobResult:
    """Say which process ran ``job``; the job named ``die`` kills its worker."""
    if job.name == "die":
        os.kill(os.getpid(), signal.SIGKILL)
    return JobResult(job.name, True, 0.0, detail={"pid": os.getpid()})


def _jobs(*names: str) -> list[_Job]:
    return [_Job(n) for n in names]


def _pids(results: list[JobResult]) -> set[int]:
    return {r.detail["pid"] for r in results}


def test_one_pool_serves_every_run_until_shutdown_and_a_broken_one_is_replaced():
    executor = LocalExecutor(2, _pid)
    try:
        first = executor.run(_jobs(*(f"a{i}" for i in range(6))))
        second = executor.run(_jobs("b0", "b1", "b2", "b3"))
        lone = executor.run(_jobs("c0"))  # one job: still in the pool's workers, not in this process
        assert all(r.ok for r in first + second + lone)
        workers = _pids(first)
        assert os.getpid() not in workers and 1 <= len(workers) <= 2
        assert _pids(second) <= workers and _pids(lone) <= workers  # no worker was started again
        broken = executor.run(_jobs("die", "d1"))
        assert any(not r.ok and "worker process died" in (r.error or "") for r in broken)
        after = executor.run(_jobs("e0", "e1"))
        assert all(r.ok for r in after) and not _pids(after) & workers  # a new pool took over
    finally:
        executor.shutdown()
    executor.shutdown()  # a second shutdown is a no-op


def test_one_worker_or_one_job_without_a_pool_runs_in_this_process():
    assert _pids(LocalExecutor(1, _pid).run(_jobs("a", "b"))) == {os.getpid()}
    assert _pids(LocalExecutor(2, _pid).run(_jobs("a"))) == {os.getpid()}
