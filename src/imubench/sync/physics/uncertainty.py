"""The jackknife of the physics method's uncertainties: delete-one estimates over windows of the recording."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def jackknife(deviations: FloatArray) -> float:
    """The delete-one jackknife's 1-sigma from the ``n`` leave-one-out estimates' deviations (in their unit):
    ``sqrt((n - 1) / n * sum d^2)``; NaN with under 3."""
    n = len(deviations)
    return math.sqrt((n - 1) / n * float(np.sum(np.square(deviations)))) if n >= 3 else float("nan")


def jackknife_deg(deviations_rad: FloatArray) -> float:
    """:func:`jackknife` of deviations in radians, in degrees."""
    return float(np.degrees(jackknife(deviations_rad)))
