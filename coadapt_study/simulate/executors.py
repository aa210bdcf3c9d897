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


class LocalExecutor:
    """Jobs in ``workers`` spawned worker processes, one pool kept for every :meth:`run` until
    :meth:`shutdown`, so that a command of several phases (``coadapt simulate``) starts its workers, and
    pays for their imports (torch, MuJoCo, SB3: seconds per process), once; in this process when
    ``workers`` is 1. A worker ends when this process does (:mod:`~coadapt_study.simulate.parent_death`).
    ``function`` is what a worker runs on each job (:func:`~coadapt_study.simulate.jobs.run_job`)."""

    def __init__(self, workers: int, function: Callable[..., JobResult] = run_job) -> None:
        self.workers = workers
        self.function = function
        self._pool: ProcessPoolExecutor | None = None

    def run(self, jobs: Sequence, on_done: Callable[[JobResult], None] | None = None) -> list[JobResult]:
        """Every job's result, in the order they finished; ``on_done`` is called as each finishes."""
        results: list[JobResult] = []
        if self.workers <= 1 or (len(jobs) <= 1 and self._pool is None):
            for job in jobs:
                r = self.function(job)
                results.append(r)
                if on_done:
                    on_done(r)
            return results
        pool = self._pool_started()
        broken = False
        try:
            futures = {pool.submit(self.function, job): job for job in jobs}
            for fut in as_completed(futures):
                try:
                    r = fut.result()
                except BrokenProcessPool as exc:  # a worker died hard (segfault, OOM kill)
                    r = JobResult(futures[fut].name, False, 0.0, error=f"worker process died: {exc}")
                    broken = True
                results.append(r)
                if on_done:
                    on_done(r)
        except KeyboardInterrupt:
            # Ctrl-C reached the workers too (same process group): their sessions log the interruption and
            # stop; queued jobs never start. Wait for the workers, then let the interruption propagate.
            self.shutdown(cancel=True)
            raise
        if broken:
            self.shutdown()  # a broken pool takes no more jobs: the next run starts a new one
        return results

    def _pool_started(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=mp.get_context("spawn"),
                initializer=die_with_parent,
                initargs=(os.getpid(),),
            )
        return self._pool

    def shutdown(self, cancel: bool = False) -> None:
        """Wait for the workers to finish (``cancel``: drop the queued jobs first) and end them."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=cancel)
            self._pool = None


def run_local(
    jobs: Sequence, workers: int, on_done: Callable[[JobResult], None] | None = None
) -> list[JobResult]:
    """Run ``jobs`` in a :class:`LocalExecutor` of ``workers`` processes, started and ended here."""
    executor = LocalExecutor(workers)
    try:
        return executor.run(jobs, on_done)
    finally:
        executor.shutdown()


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
