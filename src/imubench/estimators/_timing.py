"""Sampling-time checks shared by estimators that need a fixed rate."""

from __future__ import annotations

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import ImuSeries, stamp_jitter

#: Largest relative deviation of one interval from the median that counts as a fixed rate as it is.
RATE_TOLERANCE = 0.1
#: Stamps within this fraction of an interval of one straight line (sample index against time) are a
#: fixed-rate sensor's samples stamped with noise (a host's USB or Bluetooth stamps): the filter runs at
#: the line's rate.
STAMP_NOISE = 0.5
#: Stamps that stray further, but within this many intervals of the line, are a host's stamps of a fixed-rate sensor
#: read late now and then (a mocap export's IMU column: 11.5 ms at 6 ms): the filter still runs at the line's rate,
#: and the data health says how far they jitter (:func:`stamp_jitter`, check ``jitter``). Beyond, the rate is not one rate.
JITTER_LIMIT = 5.0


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
    slope, worst, _ = stamp_jitter(t)
    if slope > 0 and worst <= JITTER_LIMIT * slope:
        return slope, True
    first = int(np.argmax(off)) + 1
    raise ImubenchError(
        f"this filter needs a fixed sample rate: interval {dt[first - 1]:.6g} s before this sample, median {ts:.6g} s; the stamps "
        f"stray up to {worst * 1e3:.3g} ms from one rate's line (at most {JITTER_LIMIT:g} intervals for a host's stamps)",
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
