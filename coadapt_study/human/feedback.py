"""The two feedback channels to the human (paper section II.D).

- Channel 1, vibrotactile: eq. 13, a double Gaussian of the force error, as a rumble intensity in [0, 1].
- Channel 2, visual: eq. 14, the dominance score ``C = RMS(F_AI) / (RMS(F_AI) + RMS(F_human))`` in [0, 1]
  (0 = full human control, 1 = full robot control), per episode and as a running value for the display.

Forces are press magnitudes in N (see :mod:`coadapt_study.protocol.human`); force errors are in N.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from coadapt_study.errors import CoadaptError
from coadapt_study.protocol.human import FeedbackConfig
from coadapt_study.protocol.loader import shipped_protocol

#: Dominance when neither agent applies any force: no human contribution counts as full robot control.
DOMINANCE_WHEN_BOTH_ZERO = 1.0


class FeedbackInputError(CoadaptError, ValueError):
    """A feedback function received a non-finite value, an empty signal or signals of different lengths."""


def _check_finite_scalar(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise FeedbackInputError(f"{name} must be finite, got {value}")
    return value


def vibrotactile_intensity(force_error_n: float, cfg: FeedbackConfig | None = None) -> float:
    """Eq. 13 as a rumble intensity in [0, 1]: ``(a·g(e; sigma_w) + b·g(e; sigma_n)) / (a + b)``.

    ``g(e; sigma) = exp(-(e - mu)² / (2 sigma²))`` is an unnormalised Gaussian, so the result is exactly 1 at
    ``e = mu`` and falls towards 0 as ``|e - mu|`` grows (it underflows to 0.0 beyond roughly 38·max sigma).

    Args:
        force_error_n: force error ``e`` in N (reference minus measured).
        cfg: eq. 13 parameters; the shipped protocol's (the paper's) when omitted.

    Raises:
        FeedbackInputError: ``force_error_n`` is NaN or infinite.
    """
    cfg = cfg or shipped_protocol().human.feedback
    e = _check_finite_scalar("force_error_n", force_error_n) - cfg.mu
    e2 = e * e
    wide = math.exp(-e2 / (2.0 * cfg.sigma_w * cfg.sigma_w))
    narrow = math.exp(-e2 / (2.0 * cfg.sigma_n * cfg.sigma_n))
    return min(1.0, (cfg.a * wide + cfg.b * narrow) / (cfg.a + cfg.b))


def vibrotactile_intensity_array(
    force_error_n: ArrayLike, cfg: FeedbackConfig | None = None
) -> NDArray[np.float64]:
    """Vectorised :func:`vibrotactile_intensity`: same shape as ``force_error_n`` (N), values in [0, 1]."""
    cfg = cfg or shipped_protocol().human.feedback
    e = np.asarray(force_error_n, dtype=np.float64)
    if not np.all(np.isfinite(e)):
        raise FeedbackInputError(
            f"force_error_n must be finite, got {int(np.sum(~np.isfinite(e)))} non-finite values"
        )
    e2 = np.square(e - cfg.mu)
    out = cfg.a * np.exp(-e2 / (2.0 * cfg.sigma_w**2)) + cfg.b * np.exp(-e2 / (2.0 * cfg.sigma_n**2))
    out /= cfg.a + cfg.b
    return np.minimum(out, 1.0, out=out)


def _rms_pair(f_ai: ArrayLike, f_human: ArrayLike) -> tuple[float, float]:
    ai = np.asarray(f_ai, dtype=np.float64)
    hu = np.asarray(f_human, dtype=np.float64)
    if ai.ndim != 1 or hu.ndim != 1:
        raise FeedbackInputError(f"force signals must be 1-D, got shapes {ai.shape} and {hu.shape}")
    if ai.shape != hu.shape:
        raise FeedbackInputError(f"f_ai and f_human must have the same length, got {ai.size} and {hu.size}")
    if ai.size == 0:
        raise FeedbackInputError("force signals are empty; dominance needs at least one sample")
    for name, arr in (("f_ai", ai), ("f_human", hu)):
        if not np.all(np.isfinite(arr)):
            raise FeedbackInputError(
                f"{name} must be finite, got {int(np.sum(~np.isfinite(arr)))} non-finite values"
            )
    return float(np.sqrt(np.mean(np.square(ai)))), float(np.sqrt(np.mean(np.square(hu))))


def dominance_from_rms(rms_ai: float, rms_human: float) -> float:
    """Eq. 14 from the two RMS values (N): in [0, 1]; 1.0 when both are zero (no human contribution)."""
    total = rms_ai + rms_human
    if total <= 0.0:
        return DOMINANCE_WHEN_BOTH_ZERO
    return rms_ai / total


def dominance_score(f_ai: ArrayLike, f_human: ArrayLike) -> float:
    """Eq. 14 over one episode: ``RMS(F_AI) / (RMS(F_AI) + RMS(F_human))``.

    Args:
        f_ai: the robot agent's force signal, N, one value per agent tick.
        f_human: the human's force signal, N, same length.

    Returns:
        C in [0, 1]: 0 = full human control, 1 = full robot control. 1.0 when the human applies nothing,
        including the 0/0 case where neither agent applies any force.

    Raises:
        FeedbackInputError: non-finite values, empty signals, or different lengths.
    """
    rms_ai, rms_human = _rms_pair(f_ai, f_human)
    return dominance_from_rms(rms_ai, rms_human)


class RunningDominance:
    """Eq. 14 over the last ``window_steps`` agent ticks, for the live display.

    Keeps the squared forces in a ring buffer and sums it at every update (a window is ~50 ticks, a
    microsecond of work at 50 Hz). Running add/subtract sums were tried first and lost all precision
    when a large sample left the window ahead of tiny ones (cancellation).
    """

    def __init__(self, window_steps: int) -> None:
        if isinstance(window_steps, bool) or not isinstance(window_steps, int) or window_steps < 1:
            raise FeedbackInputError(f"window_steps must be an int >= 1, got {window_steps!r}")
        self.window_steps = window_steps
        self._sq_ai = np.zeros(window_steps)
        self._sq_human = np.zeros(window_steps)
        self.reset()

    @classmethod
    def from_config(cls, cfg: FeedbackConfig, tick_s: float) -> RunningDominance:
        """A window of ``cfg.dominance_window_s`` at an agent tick of ``tick_s`` s (at least one tick)."""
        tick_s = _check_finite_scalar("tick_s", tick_s)
        if tick_s <= 0.0:
            raise FeedbackInputError(f"tick_s must be > 0 s, got {tick_s}")
        return cls(max(1, round(cfg.dominance_window_s / tick_s)))

    def reset(self) -> None:
        """Forget all samples (e.g. at the start of an episode)."""
        self._sq_ai.fill(0.0)
        self._sq_human.fill(0.0)
        self._sum_ai = 0.0
        self._sum_human = 0.0
        self._next = 0
        self._count = 0

    @property
    def count(self) -> int:
        """Number of samples in the window (at most ``window_steps``)."""
        return self._count

    @property
    def value(self) -> float:
        """Current dominance in [0, 1]; 1.0 before any sample."""
        if self._count == 0:
            return DOMINANCE_WHEN_BOTH_ZERO
        return dominance_from_rms(
            math.sqrt(max(self._sum_ai, 0.0) / self._count),
            math.sqrt(max(self._sum_human, 0.0) / self._count),
        )

    def series(self, f_ai: ArrayLike, f_human: ArrayLike) -> NDArray[np.float64]:
        """The running dominance after each tick of two whole signals (N), from an empty window.

        The same values as :meth:`update` called tick by tick after :meth:`reset` (which this does);
        for signals generated in one go, such as a fake cohort's episodes.

        Raises:
            FeedbackInputError: the signals are not 1-D, differ in length, or hold non-finite values.
        """
        ai = np.asarray(f_ai, dtype=np.float64)
        hu = np.asarray(f_human, dtype=np.float64)
        if ai.ndim != 1 or ai.shape != hu.shape:
            raise FeedbackInputError(f"force signals must be 1-D of one length, got {ai.shape}, {hu.shape}")
        self.reset()
        return np.array([self.update(a, h) for a, h in zip(ai.tolist(), hu.tolist(), strict=True)])

    def update(self, f_ai: float, f_human: float) -> float:
        """Add one agent tick's forces (N) and return the dominance over the last window."""
        sq_ai = _check_finite_scalar("f_ai", f_ai) ** 2
        sq_human = _check_finite_scalar("f_human", f_human) ** 2
        i = self._next
        self._sq_ai[i] = sq_ai
        self._sq_human[i] = sq_human
        self._next = (i + 1) % self.window_steps
        self._count = min(self._count + 1, self.window_steps)
        self._sum_ai = float(self._sq_ai.sum())
        self._sum_human = float(self._sq_human.sum())
        return self.value
