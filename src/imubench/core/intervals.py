"""Intervals from a moving-block bootstrap's draws (pure numpy; scipy's t quantile)."""

from __future__ import annotations

import numpy as np


def t_half_width(draws: np.ndarray, m: int, level: float) -> float:
    """Half the width of a t interval (``m - 1`` degrees of freedom) on the standard error of a block bootstrap's
    ``draws`` over ``m`` blocks, with ``m / (m - 1)`` (the blocks' own variance is a sample's): with a few blocks
    of errors correlated in time the draws' percentiles are too narrow (bench/results/known_answers.md: the NEES,
    the paired test's and the drift's intervals use it)."""
    from scipy.special import stdtrit  # the t quantile, without importing scipy.stats (a second of start-up)

    if m < 2:
        return 0.0
    return float(stdtrit(m - 1, 0.5 + level / 2.0) * np.std(draws, ddof=1) * np.sqrt(m / (m - 1)))


def mean_t_interval(values: np.ndarray, level: float) -> tuple[float, float, float]:
    """The mean of independent ``values`` (one per recording: the recordings are independent draws, where a recording's
    samples are not) and its t interval (``n - 1`` degrees of freedom): ``(mean, low, high)``, the interval NaN with
    fewer than two values.

    >>> [round(v, 3) for v in mean_t_interval(np.array([1.0, 2.0, 3.0]), 0.95)]
    [2.0, -0.484, 4.484]
    """
    from scipy.special import stdtrit

    v = np.asarray(values, dtype=float)
    mean = float(np.mean(v)) if len(v) else float("nan")
    if len(v) < 2:
        return mean, float("nan"), float("nan")
    half = float(stdtrit(len(v) - 1, 0.5 + level / 2.0) * np.std(v, ddof=1) / np.sqrt(len(v)))
    return mean, mean - half, mean + half
