"""Attitude estimators behind one registry, keyed by name.

An estimator is an :class:`~imubench.estimators.entry.EstimatorEntry`: a callable ``(imu: ImuSeries, **params) ->
AttitudeSeries`` that returns ``q_earth_sensor`` (parent: the estimator's earth frame, child: ``imu.frame``) on the
IMU's timestamps, where the output at sample k includes sample k, with its contract: its parameters' dataclass, the
parent frame of its output (with and without a magnetometer) and whether it needs the magnetometer.

Built-in names map to ``"module:ENTRY"`` strings and are imported only when used. Other packages add estimators
without editing imubench, through the entry-point group ``imubench.estimators``::

    [project.entry-points."imubench.estimators"]
    myfilter = "mypackage.filters:MYFILTER"      # an EstimatorEntry named "myfilter"
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.registry import Registry
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.estimators.entry import EstimatorEntry

Estimator = Callable[..., AttitudeSeries]

ENTRY_POINT_GROUP = "imubench.estimators"

BUILTIN: dict[str, str] = {
    "vqf6d": "imubench.estimators.baselines:VQF6D",
    "vqf9d": "imubench.estimators.baselines:VQF9D",
    "madgwick": "imubench.estimators.baselines:MADGWICK",
    "mahony": "imubench.estimators.baselines:MAHONY",
    "imufusion": "imubench.estimators.baselines:IMUFUSION",
    "ic3-euler": "imubench.estimators.ic3:IC3_EULER",
    "wb3": "imubench.estimators.wb3:WB3",
    "wb3-fixed": "imubench.estimators.wb3:WB3_FIXED",
    "wb3-reference": "imubench.estimators.wb3:WB3_REFERENCE",
}


#: The estimators by name (:class:`~imubench.core.registry.Registry`: the built-in ones, then the entry points').
ESTIMATORS: Registry[EstimatorEntry] = Registry(ENTRY_POINT_GROUP, BUILTIN, "estimator", EstimatorEntry)


def available() -> dict[str, str]:
    """Every estimator name -> where it comes from (built-in target or entry point)."""
    return ESTIMATORS.targets()


def get(name: str) -> EstimatorEntry:
    """The estimator called ``name``; a clear error lists the names there are."""
    return ESTIMATORS.get_or_raise(name, sort=True)


def warm(name: str) -> None:
    """Run estimator ``name`` once on a still, level second of IMU data (100 Hz, with a magnetometer), so that its
    modules are imported and its compiled kernels loaded, or compiled on the first run after installing: the run
    on the data that follows costs only its own work. Worth it beside reading the data (``imubench estimate``
    and ``imubench score`` read a long file in a second process meanwhile). An estimator that does not take
    such data is left to say so on the real data (nothing here is kept, nothing raised but an unknown name)."""
    estimator = get(name)
    n = 100
    still = ImuSeries(np.arange(n) * 0.01, np.zeros((n, 3)), np.tile([0.0, 0.0, 9.81], (n, 1)), np.tile([20.0, 0.0, -40.0], (n, 1)),
                      frame="still", source="a still second (estimators.warm)")
    try:
        estimator(still)
    except Exception:  # noqa: BLE001 - a set-up run only: the real data's run raises what is wrong
        pass


#: An interval longer than this many median intervals (and than ``RESTART_GAP_MIN_S``) is a hole in the raw data:
#: every estimator restarts after it, rather than integrate across it in one step.
RESTART_GAP_FACTOR, RESTART_GAP_MIN_S = 5.0, 0.02
#: A piece between holes with fewer samples than this gets no attitude (a filter cannot start on it).
MIN_SEGMENT = 20


def segments(imu: ImuSeries) -> list[tuple[int, int]]:
    """``(start, stop)`` index ranges of ``imu`` between its holes (:data:`RESTART_GAP_FACTOR`)."""
    dt = np.diff(imu.t_s)
    cuts = np.flatnonzero((dt > RESTART_GAP_FACTOR * float(np.median(dt))) & (dt > RESTART_GAP_MIN_S)) + 1 if len(dt) else np.empty(0, int)
    bounds = [0, *cuts.tolist(), len(imu)]
    return list(zip(bounds[:-1], bounds[1:]))


def estimate(imu: ImuSeries, name: str, **params: Any) -> AttitudeSeries:
    """Run estimator ``name`` on ``imu`` with ``params``; returns ``q_earth_sensor``.

    Across a hole in the raw data (an interval over :data:`RESTART_GAP_FACTOR` median intervals: lost frames, a
    paused recording) no estimator integrates: it is restarted on each piece between holes, and the
    output marks the hole as a gap (``gap_t_s``), so the scorer never interpolates across it and counts
    the reference samples there as gaps. A piece shorter than :data:`MIN_SEGMENT` samples is a gap too.
    """
    estimator = get(name)
    pieces = segments(imu)
    if len(pieces) == 1:
        return estimator(imu, **params)
    outs, gaps = [], []
    for k, (start, stop) in enumerate(pieces):
        if k > 0:
            gaps.append(0.5 * (imu.t_s[start - 1] + imu.t_s[start]))
        if stop - start < MIN_SEGMENT:
            gaps.extend(imu.t_s[start:stop])
            continue
        outs.append(estimator(imu.window(start, stop), **params))
    if not outs:
        raise ImubenchError(f"the raw data have no stretch of {MIN_SEGMENT} samples without a hole: nothing to estimate",
                            source=imu.source)
    first = outs[0]
    return AttitudeSeries(
        np.concatenate([o.t_s for o in outs]), np.concatenate([o.q_wxyz for o in outs]), parent=first.parent, child=first.child,
        source=first.source, clock=first.clock, gap_t_s=np.concatenate([np.asarray(gaps, float), *[o.gap_t_s for o in outs]]),
    )


__all__ = ["BUILTIN", "ENTRY_POINT_GROUP", "ESTIMATORS", "Estimator", "EstimatorEntry", "available", "estimate", "get", "warm"]
