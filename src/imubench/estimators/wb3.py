"""The WB-3 EKF: the filterpy reference, the compiled batch kernel, and their registry entries.

The model is in :mod:`imubench.estimators.wb3_model`. :class:`Wb3Ekf` is the reference: one
``filterpy.kalman.ExtendedKalmanFilter`` step per sample (its ``predict_x`` is overridden:
filterpy's default ``x = F x + B u`` is the wrong propagation for a quaternion), about
100 microseconds per sample. :func:`run` is the same filter compiled with numba
(:mod:`imubench.estimators.wb3_kernel`), equal to the reference to 1e-9 on every sample.

Registry names: ``wb3`` (R-adaptive, compiled), ``wb3-fixed`` (fixed R, compiled),
``wb3-reference`` (R-adaptive, filterpy). All return ``q_nwu_sensor`` (parent
``wb3ekf_nwu``; ``wb3ekf_earth_6d`` without a magnetometer), and take
:class:`~imubench.estimators.wb3_model.Wb3Params` fields as parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.estimators import wb3_model as model
from imubench.estimators.entry import EstimatorEntry
from imubench.estimators.wb3_model import EARTH, EARTH_6D, Wb3Params, Wb3State

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Wb3Result:
    """A run's output, one row per sample.

    Attributes:
        q: ``q_nwu_sensor`` (T, 4).
        bias_rad_s: the gyro bias estimate (T, 3).
        acc_var_g2: the accelerometer variance used (eq. 12, or the fixed one) (T,).
        innovation_acc: accelerometer innovation, g (T, 3).
        innovation_mag: horizontal-north innovation (T, 3); NaN where no yaw update ran.
        nis_acc, nis_mag: normalised innovation squared of each update (T,).
        att_cov_rad2: the attitude error's covariance after each sample, rad^2, sensor frame (T, 3, 3):
            :func:`~imubench.estimators.wb3_model.attitude_covariance` of the state's covariance (float32 from
            :func:`run`, enough for a NEES).
        state: the state after the last sample (resume a run from it).
    """

    q: FloatArray
    bias_rad_s: FloatArray
    acc_var_g2: FloatArray
    innovation_acc: FloatArray
    innovation_mag: FloatArray
    nis_acc: FloatArray
    nis_mag: FloatArray
    att_cov_rad2: FloatArray
    state: Wb3State


def _dt(t_s: FloatArray) -> FloatArray:
    dt = np.diff(t_s, prepend=t_s[0])
    if len(t_s) > 1:
        dt[0] = dt[1]  # the first sample only initialises
    return dt


class Wb3Ekf:
    """The reference WB-3 EKF on filterpy 2, one sample at a time.

    Start from :func:`~imubench.estimators.wb3_model.initial_state` or from a saved
    :class:`Wb3State` (a run resumed from its state continues exactly); :attr:`state` is a
    copy of the current one.
    """

    def __init__(self, params: Wb3Params, state: Wb3State) -> None:
        from filterpy.kalman import ExtendedKalmanFilter

        class Ekf(ExtendedKalmanFilter):
            x_next: FloatArray

            def predict_x(self, u=0):  # filterpy's default x = F x + B u is wrong for a quaternion
                self.x = self.x_next

        self.params = params
        self._kf = Ekf(dim_x=7, dim_z=3)
        self._kf.x = state.x.copy()
        self._kf.P = state.P.copy()
        self._st = state.copy()

    @property
    def state(self) -> Wb3State:
        s = self._st.copy()
        s.x, s.P = self._kf.x.copy(), self._kf.P.copy()
        return s

    def step(self, dt: float, gyr: FloatArray, acc: FloatArray, mag: FloatArray | None) -> dict[str, Any]:
        """Process one sample (rad/s, m/s^2, any field unit) ``dt`` seconds after the last; its diagnostics."""
        p, kf, st = self.params, self._kf, self._st
        if st.n > 0:
            kf.x_next, kf.F, kf.Q = model.predict(kf.x, gyr, dt, p)
            kf.predict()
        st.acc_norms = np.append(st.acc_norms, np.linalg.norm(acc) / p.gravity_m_s2)[-(st.n_window + 1):]
        r_acc = model.acc_variance(st.acc_norms, p)
        kf.update(acc / p.gravity_m_s2, model.jac_up, model.h_up, R=r_acc * np.eye(3))
        innov_acc, nis_acc = kf.y.copy(), float(kf.y @ kf.SI @ kf.y)
        kf.x[:4] /= np.linalg.norm(kf.x[:4])
        innov_mag, nis_mag = np.full(3, np.nan), np.nan
        north = model.horizontal_north(mag, kf.x) if mag is not None else None
        if north is not None:
            kf.update(north, model.jac_north, model.h_north, R=p.mag_var * np.eye(3))
            innov_mag, nis_mag = kf.y.copy(), float(kf.y @ kf.SI @ kf.y)
            kf.x[:4] /= np.linalg.norm(kf.x[:4])
        st.n += 1
        return {"q": kf.x[:4].copy(), "bias": kf.x[4:].copy(), "acc_var": r_acc, "innovation_acc": innov_acc,
                "innovation_mag": innov_mag, "nis_acc": nis_acc, "nis_mag": nis_mag,
                "att_cov": model.attitude_covariance(kf.x[:4], kf.P[:4, :4])}


def _inputs(imu: ImuSeries, params: Wb3Params, state: Wb3State | None):
    gyr = np.ascontiguousarray(imu.gyr_rad_s, dtype=float)
    acc = np.ascontiguousarray(imu.acc_m_s2, dtype=float)
    mag = None if imu.mag_uT is None else np.ascontiguousarray(imu.mag_uT, dtype=float)
    dt = _dt(imu.t_s)
    if state is None:
        if not np.linalg.norm(acc[0]) > 0:
            raise ImubenchError("the first accelerometer sample is zero: no tilt to start from", source=imu.source, sample=0)
        state = model.initial_state(acc[0], None if mag is None else mag[0], params, float(np.median(dt)))
    return dt, gyr, acc, mag, state


def run_reference(imu: ImuSeries, params: Wb3Params = Wb3Params(), state: Wb3State | None = None) -> Wb3Result:
    """The reference filter over a whole recording (from ``state``, or initialised from the first sample)."""
    dt, gyr, acc, mag, state = _inputs(imu, params, state)
    f = Wb3Ekf(params, state)
    rows = [f.step(dt[k], gyr[k], acc[k], None if mag is None else mag[k]) for k in range(len(dt))]
    return Wb3Result(
        *(np.array([r[key] for r in rows]) for key in ("q", "bias", "acc_var", "innovation_acc", "innovation_mag", "nis_acc", "nis_mag",
                                                             "att_cov")),
        f.state,
    )


def run(imu: ImuSeries, params: Wb3Params = Wb3Params(), state: Wb3State | None = None) -> Wb3Result:
    """The compiled filter over a whole recording; equal to :func:`run_reference`."""
    from imubench.estimators.wb3_kernel import read_only, run_batch

    dt, gyr, acc, mag, state = _inputs(imu, params, state)
    window = np.zeros(state.n_window + 1)
    n_norms = min(len(state.acc_norms), len(window))
    if n_norms:
        window[len(window) - n_norms:] = state.acc_norms[-n_norms:]
    x, P = state.x.copy(), state.P.copy()
    samples = [read_only(a) for a in (dt, gyr, acc, np.zeros((len(dt), 3)) if mag is None else mag)]
    outputs = run_batch(*samples, mag is not None, int(state.n), x, P, window, int(n_norms), _kernel_params(params))
    n_norms = int(outputs[-1])
    end = Wb3State(x, P, state.n_window, window[len(window) - n_norms:].copy(), state.n + len(dt))
    return Wb3Result(*outputs[:-1], end)


def _kernel_params(p: Wb3Params) -> FloatArray:
    return np.array([
        float(p.adaptive), p.acc_var_floor_g2, p.acc_var_g2, p.mag_var, p.gyro_noise_rad_s,
        p.bias_walk_rad_s_sqrt_s, p.gravity_m_s2,
    ])


def _series(imu: ImuSeries, result: Wb3Result, name: str) -> AttitudeSeries:
    parent = EARTH if imu.mag_uT is not None else EARTH_6D
    return AttitudeSeries(imu.t_s, result.q, parent=parent, child=imu.frame, source=f"{name} of {imu.source}", clock=imu.clock,
                          cov_rad2=result.att_cov_rad2)


def wb3(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """WB-3 EKF, R-adaptive (compiled): ``q_nwu_sensor`` on ``imu.t_s``, with its attitude covariance."""
    return _series(imu, run(imu, Wb3Params.from_dict(params)), "wb3")


def wb3_fixed(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """WB-3 EKF with a fixed accelerometer covariance ``acc_var_g2`` (compiled)."""
    return _series(imu, run(imu, Wb3Params.from_dict({**params, "adaptive": False})), "wb3-fixed")


def wb3_reference(imu: ImuSeries, **params: Any) -> AttitudeSeries:
    """WB-3 EKF, R-adaptive, the filterpy reference (slow)."""
    return _series(imu, run_reference(imu, Wb3Params.from_dict(params)), "wb3-reference")


#: The registry's entries (:data:`imubench.estimators.BUILTIN`): NWU with a magnetometer, an earth frame of their own
#: (heading arbitrary) without one.
WB3 = EstimatorEntry("wb3", wb3, Wb3Params, EARTH, needs_mag=False, parent_6d=EARTH_6D, summary="the WB-3 EKF, R-adaptive (compiled)")
WB3_FIXED = EstimatorEntry("wb3-fixed", wb3_fixed, Wb3Params, EARTH, needs_mag=False, parent_6d=EARTH_6D,
                           summary="the WB-3 EKF with a fixed accelerometer covariance")
WB3_REFERENCE = EstimatorEntry("wb3-reference", wb3_reference, Wb3Params, EARTH, needs_mag=False, parent_6d=EARTH_6D,
                               summary="the WB-3 EKF, the filterpy reference (slow)")
