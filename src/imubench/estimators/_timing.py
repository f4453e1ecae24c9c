"""Sampling-time checks shared by estimators that need a fixed rate."""

from __future__ import annotations

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import ImuSeries

#: Largest relative deviation of one interval from the median that a fixed-rate filter accepts.
RATE_TOLERANCE = 0.1


def fixed_sample_time(imu: ImuSeries) -> float:
    """The sample time (s) of a regularly sampled IMU series, or an error naming the bad sample."""
    dt = np.diff(imu.t_s)
    ts = float(np.median(dt))
    off = np.abs(dt - ts) > RATE_TOLERANCE * ts
    if off.any():
        k = int(np.argmax(off)) + 1
        raise ImubenchError(
            f"this filter needs a fixed sample rate: interval {dt[k - 1]:.6g} s before this sample, median {ts:.6g} s",
            source=imu.source,
            sample=k,
        )
    return ts
