"""``--tensorboard DIR``: PPO's training statistics through SB3's own logger, one folder per run.

SB3's logger (``stable_baselines3.common.logger.configure``) writes what PPO records each update
(``train/*``: losses, clip fraction, approximate KL, explained variance, exploration sd; ``time/*``;
and, in a run whose diagnostics are recorded (the arm runs with a pusher), ``coadaptive/*``: what the
importance rule did in each update, :mod:`coadapt_study.ppo.diagnostics`) in the formats asked for.
The ``tensorboard`` format needs the optional ``tensorboard`` package
(``pip install 'coadapt-study[tensorboard]'``); without it the commands stop with a one-line error
before any training starts. Each run logs to its own subfolder of DIR (:func:`run_log_folder`), so a
cohort's runs sit side by side in one TensorBoard view. SB3 names its event files uniquely (time and
host), so a second run into the same folder adds a file and never overwrites one.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence
from pathlib import Path

from stable_baselines3.common.logger import Logger, configure

from coadapt_study.errors import CoadaptError


class TensorboardError(CoadaptError):
    """``--tensorboard`` asked for, but the optional package it needs is not installed."""


#: The SB3 logger formats ``--tensorboard`` writes.
FORMATS: tuple[str, ...] = ("tensorboard",)
#: The package the ``tensorboard`` format needs, and the extra that installs it.
PACKAGE = "tensorboard"
EXTRA = "coadapt-study[tensorboard]"


def check_available(root: Path, formats: Sequence[str] | None = None) -> None:
    """Raise :class:`TensorboardError` if a format's package is missing (before any run starts)."""
    if PACKAGE in (FORMATS if formats is None else formats) and importlib.util.find_spec(PACKAGE) is None:
        raise TensorboardError(
            f"--tensorboard {root}: the {PACKAGE!r} package is not installed (pip install '{EXTRA}')"
        )


def run_log_folder(root: Path, run: str) -> Path:
    """The log folder of one run (e.g. ``T1-s0``) under the ``--tensorboard`` folder ``root``."""
    return Path(root) / run


def training_logger(root: Path, run: str, formats: Sequence[str] | None = None) -> Logger:
    """SB3's logger writing ``formats`` (default :data:`FORMATS`) to ``run_log_folder(root, run)``."""
    chosen = list(FORMATS if formats is None else formats)
    check_available(root, chosen)
    folder = run_log_folder(root, run)
    folder.mkdir(parents=True, exist_ok=True)
    return configure(str(folder), chosen)
