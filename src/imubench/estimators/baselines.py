"""Established filters wrapped into the project's frames.

VQF (Laidig & Seel 2023, the ``vqf`` package): ``quat6D``/``quat9D`` are ``q_earth_sensor``
(sensor to earth, scalar first) with an ENU earth frame in 9D (x east, y magnetic north,
z up) and a z-up frame of arbitrary heading in 6D. Inputs in rad/s, m/s^2 and any field
unit; arrays must be C-contiguous float64.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.estimators._timing import fixed_sample_time


def _vqf(imu: ImuSeries, key: str, parent: str, use_mag: bool, params: dict[str, Any]) -> AttitudeSeries:
    from vqf import VQF

    ts = fixed_sample_time(imu)
    try:
        f = VQF(ts, **params)
    except TypeError as err:
        raise ImubenchError(f"VQF does not take these parameters {sorted(params)}: {err}") from None
    gyr = np.ascontiguousarray(imu.gyr_rad_s, dtype=float)
    acc = np.ascontiguousarray(imu.acc_m_s2, dtype=float)
    if use_mag:
        if imu.mag_uT is None:
            raise ImubenchError("vqf9d needs magnetometer data; use vqf6d without one", source=imu.source)
        out = f.updateBatch(gyr, acc, np.ascontiguousarray(imu.mag_uT, dtype=float))
    else:
        out = f.updateBatch(gyr, acc)
    return AttitudeSeries(imu.t_s, out[key], parent=parent, child=imu.frame, source=f"{key} of {imu.source}", clock=imu.clock)


def vqf9d(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """VQF with magnetometer: ``q_enu_sensor`` (ENU earth frame), on ``imu.t_s``."""
    return _vqf(imu, "quat9D", "vqf_enu", True, params)


def vqf6d(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """VQF without magnetometer: ``q_earth_sensor``, earth z up, heading arbitrary."""
    return _vqf(imu, "quat6D", "vqf_earth_6d", False, params)
