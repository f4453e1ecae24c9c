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
