"""The contract of an estimator in the registry (:data:`imubench.estimators.ESTIMATORS`): what it runs, its parameters'
dataclass, the frames of its output and whether it needs the magnetometer."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries


@dataclass(frozen=True)
class EstimatorEntry:
    """An estimator of the registry, as a built-in one or another package's entry point names it.

    Attributes:
        name: its name in the registry.
        run: ``(imu, **params) -> AttitudeSeries``: ``q_parent_sensor`` (parent: :attr:`parent`, child: ``imu.frame``) on
            ``imu.t_s``, where the output at sample k includes sample k.
        params: the dataclass of its parameters (the keyword arguments ``run`` takes; None: it takes none).
        parent: the parent frame of its output, naming its earth convention (``*_enu``, ``*_ned``, ``*_nwu``; an alignment
            builds ``q_world`` from it) or, where the heading is arbitrary, a frame of its own.
        needs_mag: whether it needs the magnetometer: an IMU without one is refused before it runs.
        parent_6d: the parent frame without a magnetometer, where it runs without one (None: as :attr:`parent`).
        summary: one line on what it is.
    """

    name: str
    run: Callable[..., AttitudeSeries]
    params: type | None
    parent: str
    needs_mag: bool
    parent_6d: str | None = None
    summary: str = ""

    def __call__(self, imu: ImuSeries, **params: Any) -> AttitudeSeries:
        if self.needs_mag and imu.mag_uT is None:
            raise ImubenchError(f"the estimator {self.name!r} needs magnetometer data, and this IMU has none", source=imu.source)
        if self.params is None and params:
            raise ImubenchError(f"the estimator {self.name!r} takes no parameters, got {sorted(params)}", source=imu.source)
        return self.run(imu, **params)

    def parent_for(self, has_mag: bool) -> str:
        """The parent frame of the output for an IMU with or without a magnetometer."""
        return self.parent if has_mag or self.parent_6d is None else self.parent_6d
