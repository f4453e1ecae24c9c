"""Sampling-time checks shared by estimators that need a fixed rate."""

from __future__ import annotations

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import ImuSeries

#: Largest relative deviation of one interval from the median that counts as a fixed rate as it is.
RATE_TOLERANCE = 0.1
#: Stamps within this fraction of an interval of one straight line (sample index against time) are a
#: fixed-rate sensor's samples stamped with noise (a host's USB or Bluetooth stamps): the filter runs at
#: the line's rate. Further off, a sample may be missing or doubled, and the rate is not one rate.
STAMP_NOISE = 0.5


def sample_time(imu: ImuSeries) -> tuple[float, bool]:
    """The sample time (s) of a regularly sampled IMU series, and whether its stamps jitter (the time is
    then the slope of the line fitted to the stamps); an error naming the first irregular sample where
    the stamps are not one rate. Holes in the data are not this function's: :func:`imubench.estimators.estimate`
    splits the series at them first."""
    t = imu.t_s
    dt = np.diff(t)
    ts = float(np.median(dt))
    off = np.abs(dt - ts) > RATE_TOLERANCE * ts
    if not off.any():
        return ts, False
    k = np.arange(len(t), dtype=float)
    slope, intercept = np.polyfit(k - k.mean(), t - t.mean(), 1)
    res = (t - t.mean()) - (intercept + slope * (k - k.mean()))
    if slope > 0 and float(np.abs(res).max()) <= STAMP_NOISE * slope:
        return float(slope), True
    first = int(np.argmax(off)) + 1
    raise ImubenchError(
        f"this filter needs a fixed sample rate: interval {dt[first - 1]:.6g} s before this sample, median {ts:.6g} s; the stamps "
        f"stray up to {float(np.abs(res).max()) * 1e3:.3g} ms from one rate's line (at most {STAMP_NOISE:g} interval for stamp noise)",
        source=imu.source,
        sample=first,
    )


def fixed_sample_time(imu: ImuSeries) -> float:
    """The sample time (s) a fixed-rate filter runs at (:func:`sample_time`)."""
    return sample_time(imu)[0]


def fixed_rate(imu: ImuSeries) -> tuple[float, str]:
    """The sample time (s) a fixed-rate filter runs at, and what its output's source says of it: empty for
    regular stamps, the fitted rate for jittered ones (:func:`sample_time`, once)."""
    ts, jittered = sample_time(imu)
    return ts, f" (run at {1.0 / ts:.6g} Hz, the rate of a line fitted to its jittered stamps)" if jittered else ""
