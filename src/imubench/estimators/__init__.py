"""Attitude estimators behind one registry, keyed by name.

An estimator is a callable ``(imu: ImuSeries, **params) -> AttitudeSeries`` that returns
``q_earth_sensor`` (parent: the estimator's earth frame, child: ``imu.frame``) on the
IMU's timestamps, where the output at sample k includes sample k.

Built-in names map to ``"module:function"`` strings and are imported only when used.
Other packages add estimators without editing imubench, through the entry-point group
``imubench.estimators``::

    [project.entry-points."imubench.estimators"]
    myfilter = "mypackage.filters:estimate"
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from importlib.metadata import entry_points
from typing import Any

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries

Estimator = Callable[..., AttitudeSeries]

ENTRY_POINT_GROUP = "imubench.estimators"

BUILTIN: dict[str, str] = {
    "vqf6d": "imubench.estimators.baselines:vqf6d",
    "vqf9d": "imubench.estimators.baselines:vqf9d",
    "madgwick": "imubench.estimators.baselines:madgwick",
    "mahony": "imubench.estimators.baselines:mahony",
    "imufusion": "imubench.estimators.baselines:imufusion_ahrs",
    "ic3-euler": "imubench.estimators.ic3:ic3_euler",
    "wb3": "imubench.estimators.wb3:wb3",
    "wb3-fixed": "imubench.estimators.wb3:wb3_fixed",
    "wb3-reference": "imubench.estimators.wb3:wb3_reference",
}


def available() -> dict[str, str]:
    """Every estimator name -> where it comes from (built-in target or entry point)."""
    names = dict(BUILTIN)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        names.setdefault(ep.name, ep.value)
    return names


def get(name: str) -> Estimator:
    """The estimator called ``name``; a clear error lists the names there are."""
    if name in BUILTIN:
        module, _, attr = BUILTIN[name].partition(":")
        return getattr(import_module(module), attr)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            return ep.load()
    raise ImubenchError(f"unknown estimator {name!r}: expected one of {sorted(available())}")


def estimate(imu: ImuSeries, name: str, **params: Any) -> AttitudeSeries:
    """Run estimator ``name`` on ``imu`` with ``params``; returns ``q_earth_sensor``."""
    return get(name)(imu, **params)


__all__ = ["BUILTIN", "ENTRY_POINT_GROUP", "Estimator", "available", "estimate", "get"]
