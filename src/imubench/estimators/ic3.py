"""An InertiaCube3-like filter: Euler angles with a fixed-covariance Kalman correction.

The InertiaCube3's own filter is proprietary; imubench models it as the classic design
that its behaviour points to (the paper, section 4: glitches under linear acceleration and
failure near +-90 deg pitch):

* the state is the intrinsic ZYX Euler angles (yaw, pitch, roll) of ``q_ned_sensor``,
  propagated with the Euler-rate kinematics of the gyro rate, which divide by
  ``cos(pitch)`` (clamped at ``min_cos_pitch``): near +-90 deg pitch they blow up;
* roll and pitch are corrected towards the accelerometer's tilt and yaw towards the
  tilt-compensated magnetic heading, one scalar Kalman update per angle with *fixed*
  process and measurement variances (unlike the WB-3's R-adaptive filter), so linear
  acceleration is read as tilt.

The gains do not depend on the data, so they are computed once; the recursion itself is a
loop over samples, compiled by numba.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.estimators.entry import EstimatorEntry

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class EulerKfParams:
    """Fixed noise levels of the filter (radians, seconds); the defaults are the InertiaCube3 model's.

    Attributes:
        rate_noise_rad_sqrt_s: process noise of each Euler angle, rad/sqrt(s).
        tilt_noise_rad: measurement std of roll and pitch from the accelerometer, rad.
        heading_noise_rad: measurement std of the magnetic heading, rad.
        min_cos_pitch: floor of |cos(pitch)| in the Euler-rate kinematics.
    """

    rate_noise_rad_sqrt_s: float = math.radians(1.0)
    tilt_noise_rad: float = math.radians(1.5)
    heading_noise_rad: float = math.radians(3.0)
    min_cos_pitch: float = 0.02


def _gains(n: int, dt: float, q: float, r: float) -> list[float]:
    """Kalman gains of a scalar random walk with fixed variances, starting from P = r^2."""
    p, out = r * r, []
    for _ in range(n):
        p += q * q * dt
        k = p / (p + r * r)
        p *= 1.0 - k
        out.append(k)
    return out


@njit(cache=True)
def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _recursion(dt_s, gyr, acc, mag, g_tilt, g_head, min_c, out):  # pragma: no cover - compiled (its .py_func is tested)
    """The filter over every sample, compiled by numba (the same source runs interpreted as ``_recursion.py_func``;
    a test holds the two equal)."""
    yaw = pitch = roll = 0.0
    for k in range(gyr.shape[0]):
        fx, fy, fz = acc[k, 0], acc[k, 1], acc[k, 2]
        roll_m = math.atan2(-fy, -fz)
        pitch_m = math.atan2(fx, math.sqrt(fy * fy + fz * fz))
        if k == 0:
            roll, pitch = roll_m, pitch_m
        else:
            p, q, r = gyr[k, 0], gyr[k, 1], gyr[k, 2]
            sr, cr = math.sin(roll), math.cos(roll)
            c = math.cos(pitch)
            c = math.copysign(max(abs(c), min_c), c)
            t = q * sr + r * cr
            roll += dt_s * (p + math.sin(pitch) / c * t)
            pitch += dt_s * (q * cr - r * sr)
            yaw += dt_s * t / c
            roll = _wrap(roll + g_tilt[k] * _wrap(roll_m - roll))
            pitch = min(max(pitch + g_tilt[k] * (pitch_m - pitch), -math.pi / 2), math.pi / 2)
        sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
        mx, my, mz = mag[k, 0], mag[k, 1], mag[k, 2]
        hx = cp * mx + sp * (sr * my + cr * mz)
        hy = cr * my - sr * mz
        heading = math.atan2(-hy, hx)
        yaw = heading if k == 0 else _wrap(yaw + g_head[k] * _wrap(heading - yaw))
        out[k, 0], out[k, 1], out[k, 2] = yaw, pitch, roll


def euler_kf(
    dt_s: float, gyr_rad_s: FloatArray, acc_m_s2: FloatArray, mag_uT: FloatArray, params: EulerKfParams = EulerKfParams()
) -> FloatArray:
    """Yaw, pitch, roll (rad, (T, 3)) of ``q_ned_sensor`` from samples ``dt_s`` apart.

    The sensor frame's accelerometer reads specific force (``-9.81`` on z when z points
    down at rest); the earth frame is north-east-down with north the field's horizontal part.
    """
    n = len(gyr_rad_s)
    if n == 0 or acc_m_s2.shape != (n, 3) or mag_uT.shape != (n, 3) or gyr_rad_s.shape != (n, 3) or not dt_s > 0:
        raise ImubenchError(f"expected gyro, accelerometer and magnetometer of shape (T, 3) and dt > 0, got T = {n}")
    g_tilt = np.array(_gains(n, dt_s, params.rate_noise_rad_sqrt_s, params.tilt_noise_rad))
    g_head = np.array(_gains(n, dt_s, params.rate_noise_rad_sqrt_s, params.heading_noise_rad))
    out = np.empty((n, 3))
    _recursion(float(dt_s), *(np.ascontiguousarray(a, dtype=float) for a in (gyr_rad_s, acc_m_s2, mag_uT)), g_tilt, g_head,
               float(params.min_cos_pitch), out)
    return out


def ic3_euler(imu, **params):
    """The InertiaCube3-like Euler filter as an estimator: ``q_ned_sensor`` (parameters: :class:`EulerKfParams` fields)."""
    from imubench.core.rotations import from_euler_zyx
    from imubench.core.series import AttitudeSeries
    from imubench.estimators._timing import fixed_sample_time

    if imu.mag_uT is None:
        raise ImubenchError("ic3-euler needs magnetometer data", source=imu.source)
    try:
        p = EulerKfParams(**params)
    except TypeError as err:
        raise ImubenchError(f"ic3-euler does not take these parameters {sorted(params)}: {err}") from None
    ypr = euler_kf(fixed_sample_time(imu), np.asarray(imu.gyr_rad_s, float), np.asarray(imu.acc_m_s2, float), np.asarray(imu.mag_uT, float), p)
    return AttitudeSeries(imu.t_s, from_euler_zyx(ypr), parent="ic3euler_ned", child=imu.frame, source=f"ic3-euler of {imu.source}", clock=imu.clock)


#: The registry's entry (:data:`imubench.estimators.BUILTIN`).
IC3_EULER = EstimatorEntry("ic3-euler", ic3_euler, EulerKfParams, "ic3euler_ned", needs_mag=True,
                           summary="the InertiaCube3-like Euler filter (Kalman-filtered Euler angles)")
