"""Run jobs in parallel: local worker processes, or Ray tasks on an existing (or local) Ray cluster.

Both executors run :func:`coadapt_study.simulate.jobs.run_job` on picklable job descriptions and
call ``on_done`` as each job finishes (for the overall progress bar). Ray is optional (the
``cluster`` extra); asking for it without it installed is a one-line error.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from coadapt_study.errors import CoadaptError, one_line, shown
from coadapt_study.simulate.jobs import JobResult, run_job
from coadapt_study.simulate.parent_death import die_with_parent


class ClusterError(CoadaptError):
    """Ray is not installed or the cluster cannot be reached."""


def run_local(
    jobs: Sequence, workers: int, on_done: Callable[[JobResult], None] | None = None
) -> list[JobResult]:
    """Run ``jobs`` in ``workers`` spawned worker processes (in this process when ``workers`` is 1); a worker
    ends when this process does (:mod:`~coadapt_study.simulate.parent_death`)."""
    results: list[JobResult] = []
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            r = run_job(job)
            results.append(r)
            if on_done:
                on_done(r)
        return results
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context("spawn"),
        initializer=die_with_parent,
        initargs=(os.getpid(),),
    )
    try:
        futures = {pool.submit(run_job, job): job for job in jobs}
        for fut in as_completed(futures):
            try:
                r = fut.result()
            except BrokenProcessPool as exc:  # a worker died hard (segfault, OOM kill)
                r = JobResult(futures[fut].name, False, 0.0, error=f"worker process died: {exc}")
            results.append(r)
            if on_done:
                on_done(r)
    except KeyboardInterrupt:
        # Ctrl-C reached the workers too (same process group): their sessions log the interruption and
        # stop; queued jobs never start. Wait for the workers, then let the interruption propagate.
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return results


class RayExecutor:
    """Submit jobs as Ray tasks (one CPU each) to ``address`` (``local`` starts a local instance)."""

    def __init__(self, address: str, workers: int | None = None) -> None:
        try:
            # here: Ray is the optional [cluster] extra (0.6 s to import), needed only with --ray
            import ray
        except ImportError:
            raise ClusterError("--ray needs Ray: pip install 'coadapt-study[cluster]'") from None
        self.ray = ray
        kwargs = {"include_dashboard": False, "log_to_driver": False, "ignore_reinit_error": True}
        try:
            if address == "local":
                ray.init(num_cpus=workers, **kwargs)
            else:
                ray.init(address=address, **kwargs)
        except Exception as exc:
            raise ClusterError(f"cannot connect to Ray at {shown(address)}: {one_line(exc)[:200]}") from None
        self._remote = ray.remote(num_cpus=1)(run_job)

    def run(self, jobs: Sequence, on_done: Callable[[JobResult], None] | None = None) -> list[JobResult]:
        """Run ``jobs`` as Ray tasks and gather their results as they finish."""
        pending = {self._remote.remote(job): job for job in jobs}
        results: list[JobResult] = []
        while pending:
            done, _ = self.ray.wait(list(pending), num_returns=1)
            ref = done[0]
            job = pending.pop(ref)
            try:
                r = self.ray.get(ref)
            except Exception as exc:
                r = JobResult(job.name, False, 0.0, error=f"Ray task failed: {one_line(exc)[:300]}")
            results.append(r)
            if on_done:
                on_done(r)
        return results

    def shutdown(self) -> None:
        """Disconnect (and stop a local instance)."""
        self.ray.shutdown()
