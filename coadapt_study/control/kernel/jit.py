"""How the controller's kernels are compiled: ``numba.njit`` without the GIL, with an on-disk cache.

numba's cache tracks only the source file of each cached function: a kernel compiled in
:mod:`coadapt_study.control.kernel.tick` also holds the code of :mod:`~coadapt_study.control.kernel.algebra`
and the constants of :mod:`~coadapt_study.control.kernel.layouts`, so ``tick.COMPILED_IN`` records
their SHA-256 and a test fails until it is updated with them (which edits ``tick.py`` and so
invalidates the cache).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numba as nb

#: Options of every kernel: no GIL (the display thread runs beside the control loop), IEEE arithmetic.
_JIT = {"nogil": True, "fastmath": False, "boundscheck": False}


_CACHE_REFUSED: list[str] = []  # kernels numba refused to cache (no writable cache folder)


def cached_njit(func: Callable[..., Any]) -> Callable[..., Any]:
    """``numba.njit`` with an on-disk cache, so a fresh process loads the kernels instead of compiling
    them (``coadapt bench control``'s ``first_step_*_s`` measures both).

    numba picks the cache folder: ``NUMBA_CACHE_DIR`` if set, else ``__pycache__`` beside this file, else
    (a read-only install) the user's cache folder (``$XDG_CACHE_HOME/numba`` or ``~/.cache/numba``). When
    none is writable numba refuses ``cache=True``; the kernels are then compiled in each process, with a
    warning saying so, rather than failing the import.
    """
    try:
        return nb.njit(cache=True, **_JIT)(func)
    except RuntimeError as exc:  # numba: "cannot cache function ...: no locator available"
        if not _CACHE_REFUSED:  # one warning for the module, not one per kernel
            warnings.warn(
                f"numba kernel cache disabled ({exc}); set NUMBA_CACHE_DIR to a writable folder to keep "
                "the compiled kernels between runs",
                RuntimeWarning,
                stacklevel=2,
            )
        _CACHE_REFUSED.append(func.__name__)
        return nb.njit(cache=False, **_JIT)(func)
