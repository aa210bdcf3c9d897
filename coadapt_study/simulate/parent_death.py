"""Worker processes that end with the process that started them.

A pool worker of ``coadapt simulate``, ``compare``, ``sweep`` or ``power`` whose parent is killed (SIGKILL,
the OOM killer, a ``kill`` of the main process only) would run on as an orphan: it holds its memory, and a
rerun of the same command, which sets the unfinished run folder aside and starts the run again, would have
a second writer of the same run beside it. :func:`die_with_parent`, the pool's initializer, asks Linux to
send the worker SIGTERM when its parent exits (``prctl(PR_SET_PDEATHSIG)``); the unfinished run is then set
aside and redone by the rerun, as after any crash. Other systems have no such call, and there it does
nothing.

Linux sends the signal when the *thread* that started the worker exits. A
:class:`~coadapt_study.simulate.executors.LocalExecutor`'s workers are started by the thread that submits
its jobs, which also shuts the pool down (``run_local`` within one call, ``coadapt simulate`` around its
phases), so that thread outlives them.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys

#: ``PR_SET_PDEATHSIG`` of ``<linux/prctl.h>``: the signal this process gets when its parent exits.
PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> None:
    """Have this process get SIGTERM when its parent (pid ``parent_pid``, the process that started the pool)
    exits; if it has exited already (this process was re-parented before the call), end now."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
        return  # refused (e.g. a seccomp sandbox): the worker behaves as without this call
    if os.getppid() != parent_pid:
        os.kill(os.getpid(), signal.SIGTERM)
