"""Established filters wrapped into the project's frames.

Each wrapper returns ``q_earth_sensor`` with its earth frame named after its convention
(``*_enu``, ``*_nwu``), which a test checks against a known static attitude.

VQF (Laidig & Seel 2023, the ``vqf`` package): ``quat6D``/``quat9D`` are ``q_earth_sensor``
(sensor to earth, scalar first) with an ENU earth frame in 9D (x east, y magnetic north,
z up) and a z-up frame of arbitrary heading in 6D. Inputs in rad/s, m/s^2 and any field
unit; arrays must be C-contiguous float64.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.estimators._timing import fixed_rate
from imubench.estimators.entry import EstimatorEntry

P = TypeVar("P")


def params_of(kind: type[P], params: dict[str, Any], name: str) -> P:
    """The estimator's parameters as its ``kind`` dataclass; a name it does not take is an error listing those it does."""
    try:
        return kind(**params)
    except TypeError:
        taken = [f.name for f in dataclasses.fields(kind)]  # type: ignore[arg-type]
        raise ImubenchError(f"{name} does not take these parameters {sorted(set(params) - set(taken))}: expected some of {taken}") from None


@dataclass(frozen=True)
class VqfParams:
    """VQF's tuning: its own names and defaults (``vqf.VQF(ts).params``; a test holds the two equal)."""

    tauAcc: float = 3.0
    tauMag: float = 9.0
    motionBiasEstEnabled: bool = True
    restBiasEstEnabled: bool = True
    magDistRejectionEnabled: bool = True
    biasSigmaInit: float = 0.5
    biasForgettingTime: float = 100.0
    biasClip: float = 2.0
    biasSigmaMotion: float = 0.1
    biasVerticalForgettingFactor: float = 0.0001
    biasSigmaRest: float = 0.03
    restMinT: float = 1.5
    restFilterTau: float = 0.5
    restThGyr: float = 2.0
    restThAcc: float = 0.5
    magCurrentTau: float = 0.05
    magRefTau: float = 20.0
    magNormTh: float = 0.1
    magDipTh: float = 10.0
    magNewTime: float = 20.0
    magNewFirstTime: float = 5.0
    magNewMinGyr: float = 20.0
    magMinUndisturbedTime: float = 0.5
    magMaxRejectionTime: float = 60.0
    magRejectionFactor: float = 2.0


def _vqf(imu: ImuSeries, key: str, parent: str, use_mag: bool, params: dict[str, Any]) -> AttitudeSeries:
    from vqf import VQF

    ts, note = fixed_rate(imu)
    try:
        f = VQF(ts, **dataclasses.asdict(params_of(VqfParams, params, "vqf")))
    except TypeError as err:  # a value of the wrong type
        raise ImubenchError(f"VQF does not take these parameter values {params}: {err}") from None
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
    """VQF with magnetometer: ``q_enu_sensor`` (ENU earth frame), on ``imu.t_s`` (parameters: :class:`VqfParams`)."""
    return _vqf(imu, "quat9D", "vqf_enu", True, params)


def vqf6d(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """VQF without magnetometer: ``q_earth_sensor``, earth z up, heading arbitrary (parameters: :class:`VqfParams`)."""
    return _vqf(imu, "quat6D", "vqf_earth_6d", False, params)


def _fixed_rate_arrays(imu: ImuSeries, name: str) -> tuple[float, str, np.ndarray, np.ndarray, np.ndarray]:
    """The sample time and its note (:func:`~imubench.estimators._timing.fixed_rate`), gyro, accelerometer, magnetometer."""
    if imu.mag_uT is None:
        raise ImubenchError(f"{name} needs magnetometer data", source=imu.source)
    ts, note = fixed_rate(imu)
    return ts, note, np.asarray(imu.gyr_rad_s, dtype=float), np.asarray(imu.acc_m_s2, dtype=float), np.asarray(imu.mag_uT, dtype=float)


@dataclass(frozen=True)
class MadgwickParams:
    """ahrs Madgwick's tuning: ``gain`` (None: ahrs's own default, 0.041 with a magnetometer)."""

    gain: float | None = None


@dataclass(frozen=True)
class MahonyParams:
    """ahrs Mahony's tuning: the proportional and integral gains (None: ahrs's own defaults)."""

    k_P: float | None = None
    k_I: float | None = None


def _ahrs(cls_name: str, imu: ImuSeries, parent: str, params: Any) -> AttitudeSeries:
    import ahrs.filters

    given = {k: v for k, v in dataclasses.asdict(params).items() if v is not None}  # (ahrs swallows unknown keywords silently)
    ts, note, gyr, acc, mag = _fixed_rate_arrays(imu, cls_name.lower())
    f = getattr(ahrs.filters, cls_name)(gyr=gyr, acc=acc, mag=mag, frequency=1.0 / ts, **given)
    return AttitudeSeries(imu.t_s, f.Q, parent=parent, child=imu.frame, source=f"ahrs {cls_name} of {imu.source}{note}", clock=imu.clock)


def madgwick(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """ahrs Madgwick (MARG): ``q_nwu_sensor``; parameters: :class:`MadgwickParams`."""
    return _ahrs("Madgwick", imu, "madgwick_nwu", params_of(MadgwickParams, params, "ahrs Madgwick"))


def mahony(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """ahrs Mahony (MARG): ``q_enu_sensor``; parameters: :class:`MahonyParams`."""
    return _ahrs("Mahony", imu, "mahony_enu", params_of(MahonyParams, params, "ahrs Mahony"))


@dataclass(frozen=True)
class ImufusionParams:
    """imufusion's AHRS settings, with imubench's defaults (the rejection timeout in seconds, not samples)."""

    gain: float = 0.5
    acceleration_rejection: float = 10.0
    magnetic_rejection: float = 10.0
    rejection_timeout_s: float = 5.0


def imufusion_ahrs(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """x-io imufusion AHRS in its NWU convention: ``q_nwu_sensor``.

    imufusion takes deg/s and g; its ``convention`` must be set on the settings object after
    creating it (the constructor keyword is ignored). ``rejection_timeout_s`` is converted
    to samples. Parameters: :class:`ImufusionParams`.
    """
    import imufusion

    p = dataclasses.asdict(params_of(ImufusionParams, params, "imufusion"))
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


#: The registry's entries (:data:`imubench.estimators.BUILTIN`).
VQF6D = EstimatorEntry("vqf6d", vqf6d, VqfParams, "vqf_earth_6d", needs_mag=False, summary="VQF without the magnetometer: heading arbitrary")
VQF9D = EstimatorEntry("vqf9d", vqf9d, VqfParams, "vqf_enu", needs_mag=True, summary="VQF with the magnetometer")
MADGWICK = EstimatorEntry("madgwick", madgwick, MadgwickParams, "madgwick_nwu", needs_mag=True, summary="ahrs Madgwick (MARG)")
MAHONY = EstimatorEntry("mahony", mahony, MahonyParams, "mahony_enu", needs_mag=True, summary="ahrs Mahony (MARG)")
IMUFUSION = EstimatorEntry("imufusion", imufusion_ahrs, ImufusionParams, "imufusion_nwu", needs_mag=True, summary="imufusion's AHRS")
