"""Descriptive statistics shared by the analysis modules: mean +- sample sd (or median and IQR) with the n
they rest on."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Summary:
    """Mean and sample standard deviation (ddof = 1) of ``n`` finite values; NaN where undefined."""

    n: int
    mean: float
    sd: float

    def text(self, digits: int = 2, unit: str = "", show_n: bool = False) -> str:
        """``0.42 ± 0.10`` (``0.42 (n = 1)`` for one value, ``no data`` for none)."""
        return format_summary(self, digits=digits, unit=unit, show_n=show_n)


def summarize(values: Iterable[float]) -> Summary:
    """Summary of the finite values (NaN and None are left out)."""
    arr = np.asarray([v for v in values if v is not None], dtype=float)
    arr = arr[np.isfinite(arr)]
    n = int(arr.size)
    if n == 0:
        return Summary(0, float("nan"), float("nan"))
    mean = float(arr.mean())
    sd = float(arr.std(ddof=1)) if n > 1 else float("nan")
    return Summary(n, mean, sd)


def format_summary(s: Summary, digits: int = 2, unit: str = "", show_n: bool = False) -> str:
    suffix = f" {unit}" if unit else ""
    if s.n == 0:
        return "no data"
    if s.n == 1:
        return f"{s.mean:.{digits}f}{suffix} (n = 1)"
    text = f"{s.mean:.{digits}f} ± {s.sd:.{digits}f}{suffix}"
    return f"{text} (n = {s.n})" if show_n else text


def band(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Column-wise mean, sd (0 where only one value) and count of a 2-D array with NaN gaps."""
    counts = np.sum(np.isfinite(matrix), axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        total = np.nansum(matrix, axis=0)
        mean = np.where(counts > 0, total / np.maximum(counts, 1), np.nan)
        dev = np.where(np.isfinite(matrix), matrix - mean, 0.0)
        var = np.where(counts > 1, np.sum(dev**2, axis=0) / np.maximum(counts - 1, 1), 0.0)
    return mean, np.sqrt(var), counts


def quantile_band(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Column-wise median, 25th and 75th percentile (linear interpolation) and count of a 2-D array with
    NaN gaps; NaN where a column has no value."""
    matrix = np.asarray(matrix, dtype=float)
    counts = np.sum(np.isfinite(matrix), axis=0)
    if matrix.size == 0:
        empty = np.full(matrix.shape[1] if matrix.ndim == 2 else 0, np.nan)
        return empty, empty, empty, counts
    q = np.full((3, matrix.shape[1]), np.nan)
    ok = counts > 0
    if ok.any():
        q[:, ok] = np.nanpercentile(matrix[:, ok], [50, 25, 75], axis=0)
    return q[0], q[1], q[2], counts
