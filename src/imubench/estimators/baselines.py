"""Established filters wrapped into the project's frames.

Each wrapper returns ``q_earth_sensor`` with its earth frame named after its convention
(``*_enu``, ``*_nwu``), which a test checks against a known static attitude.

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
from imubench.estimators._timing import fixed_rate


def _vqf(imu: ImuSeries, key: str, parent: str, use_mag: bool, params: dict[str, Any]) -> AttitudeSeries:
    from vqf import VQF

    ts, note = fixed_rate(imu)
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
    return AttitudeSeries(imu.t_s, out[key], parent=parent, child=imu.frame, source=f"{key} of {imu.source}{note}", clock=imu.clock)


def vqf9d(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """VQF with magnetometer: ``q_enu_sensor`` (ENU earth frame), on ``imu.t_s``."""
    return _vqf(imu, "quat9D", "vqf_enu", True, params)


def vqf6d(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """VQF without magnetometer: ``q_earth_sensor``, earth z up, heading arbitrary."""
    return _vqf(imu, "quat6D", "vqf_earth_6d", False, params)


def _fixed_rate_arrays(imu: ImuSeries, name: str) -> tuple[float, str, np.ndarray, np.ndarray, np.ndarray]:
    """The sample time and its note (:func:`~imubench.estimators._timing.fixed_rate`), gyro, accelerometer, magnetometer."""
    if imu.mag_uT is None:
        raise ImubenchError(f"{name} needs magnetometer data", source=imu.source)
    ts, note = fixed_rate(imu)
    return ts, note, np.asarray(imu.gyr_rad_s, dtype=float), np.asarray(imu.acc_m_s2, dtype=float), np.asarray(imu.mag_uT, dtype=float)


#: Parameters each ahrs filter takes from imubench (ahrs itself swallows unknown keywords silently).
AHRS_PARAMETERS = {"Madgwick": ("gain",), "Mahony": ("k_P", "k_I")}


def _ahrs(cls_name: str, imu: ImuSeries, parent: str, params: dict[str, Any]) -> AttitudeSeries:
    import ahrs.filters

    unknown = set(params) - set(AHRS_PARAMETERS[cls_name])
    if unknown:
        raise ImubenchError(f"ahrs {cls_name} does not take these parameters {sorted(unknown)}: expected some of {AHRS_PARAMETERS[cls_name]}")
    ts, note, gyr, acc, mag = _fixed_rate_arrays(imu, cls_name.lower())
    f = getattr(ahrs.filters, cls_name)(gyr=gyr, acc=acc, mag=mag, frequency=1.0 / ts, **params)
    return AttitudeSeries(imu.t_s, f.Q, parent=parent, child=imu.frame, source=f"ahrs {cls_name} of {imu.source}{note}", clock=imu.clock)


def madgwick(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """ahrs Madgwick (MARG): ``q_nwu_sensor``; parameters as ``ahrs.filters.Madgwick`` (e.g. ``gain``)."""
    return _ahrs("Madgwick", imu, "madgwick_nwu", params)


def mahony(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """ahrs Mahony (MARG): ``q_enu_sensor``; parameters as ``ahrs.filters.Mahony`` (``k_P``, ``k_I``)."""
    return _ahrs("Mahony", imu, "mahony_enu", params)


#: imufusion's AHRS settings: names accepted as estimator parameters, with imubench's defaults.
IMUFUSION_DEFAULTS = {"gain": 0.5, "acceleration_rejection": 10.0, "magnetic_rejection": 10.0, "rejection_timeout_s": 5.0}


def imufusion_ahrs(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """x-io imufusion AHRS in its NWU convention: ``q_nwu_sensor``.

    imufusion takes deg/s and g; its ``convention`` must be set on the settings object after
    creating it (the constructor keyword is ignored). ``rejection_timeout_s`` is converted
    to samples.
    """
    import imufusion

    unknown = set(params) - set(IMUFUSION_DEFAULTS)
    if unknown:
        raise ImubenchError(f"imufusion does not take these parameters {sorted(unknown)}: expected some of {sorted(IMUFUSION_DEFAULTS)}")
    p = {**IMUFUSION_DEFAULTS, **params}
    ts, note, gyr, acc, mag = _fixed_rate_arrays(imu, "imufusion")
    settings = imufusion.AhrsSettings()
    settings.convention = imufusion.CONVENTION_NWU
    settings.gain = float(p["gain"])
    settings.acceleration_rejection = float(p["acceleration_rejection"])
    settings.magnetic_rejection = float(p["magnetic_rejection"])
    settings.rejection_timeout = int(round(p["rejection_timeout_s"] / ts))
    settings.sample_rate = 1.0 / ts
    f = imufusion.Ahrs()
    f.set_settings(settings)
    f.set_sample_period(ts)
    gyr_deg, acc_g = np.degrees(gyr), acc / 9.80665
    q = np.empty((len(imu), 4))
    for k in range(len(imu)):
        f.update(gyr_deg[k], acc_g[k], mag[k])
        q[k] = f.get_quaternion()
    return AttitudeSeries(imu.t_s, q, parent="imufusion_nwu", child=imu.frame, source=f"imufusion of {imu.source}{note}", clock=imu.clock)
