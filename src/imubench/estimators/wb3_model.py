"""The WB-3 EKF of Sessa et al. (sections 2.2.1-2.2.2): model, parameters and state (pure numpy).

State ``x = [q, b]``: ``q = q_nwu_sensor`` ([w, x, y, z], rotates sensor coordinates into
the filter's earth frame) and the gyro bias ``b`` (rad/s, sensor frame). The earth frame
is the paper's GL frame: z up along gravity (``g = [0, 0, 1]`` g), x towards magnetic
north (``H = [Hx, 0, Hz]``), so y points west (north-west-up).

* **Predict** (eq. 6 with the bias state): ``q+ = q * dq(w - b)``, the exact quaternion
  exponential for a rate constant over the interval; ``b+ = b``. Jacobians are analytic
  (tests compare them with numerical ones); gyro noise enters through ``dq/dw``, the bias
  as a random walk.
* **Roll-pitch update** (Fig. 5): ``h_a(x) = C g`` (the up axis in the sensor frame,
  eq. 8-10 with the direction cosine matrix ``C = R(q)^T``: eq. 9's garbled third row
  replaced by the standard matrix), from the accelerometer in g.
* **Yaw update** (Fig. 5): ``h_m(x) = C [1, 0, 0]``, magnetic north in the sensor frame,
  from the magnetometer's part orthogonal to the *estimated* up axis, normalised. Using
  only the field's horizontal direction keeps the field's inclination (and disturbances
  of it) out of roll and pitch, which is what the paper's separate "Yaw Update" block is
  for; eq. 10's ``C H`` with the full field would tilt the estimate with every dip error.
* **R-adaptive accelerometer covariance** (eq. 12, where the text says "standard
  deviations" it means variances): ``R_a = sigma_k^2 I``,
  ``sigma_k^2 = 1/(N+1) sum_{i=k-N..k} (|a_i| - 1)^2`` over a 0.15 s window (N = 30 at
  200 Hz, 15 at 100 Hz), never below ``acc_var_floor_g2``; at the start, over the samples
  there are. The fixed-R variant uses ``acc_var_g2`` throughout.

Updates use the Joseph form; ``q`` is renormalised after each update.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.core.rotations import from_matrix

FloatArray = NDArray[np.float64]
EARTH = "wb3ekf_nwu"
EARTH_6D = "wb3ekf_earth_6d"


@dataclass(frozen=True)
class Wb3Params:
    """Tuning of the WB-3 EKF (SI units; accelerometer variances in g^2).

    Attributes:
        adaptive: R-adaptive accelerometer covariance (eq. 12); False for fixed R.
        acc_window_s: eq. 12's window, seconds (0.15 s: N = 30 at 200 Hz, 15 at 100 Hz).
        acc_var_floor_g2: least accelerometer variance of the adaptive R, g^2.
        acc_var_g2: the fixed-R variant's accelerometer variance, g^2.
        mag_var: variance of the measured horizontal north direction (a unit vector).
        gyro_noise_rad_s: white-noise std of one gyro sample, rad/s.
        bias_walk_rad_s_sqrt_s: gyro bias random walk, rad/s/sqrt(s).
        init_q_var: initial variance of each quaternion component.
        init_bias_var: initial bias variance, (rad/s)^2.
        gravity_m_s2: 1 g, to turn the accelerometer into g.
    """

    adaptive: bool = True
    acc_window_s: float = 0.15
    acc_var_floor_g2: float = 1e-4
    acc_var_g2: float = 1e-2
    mag_var: float = 1e-2
    gyro_noise_rad_s: float = 0.005
    bias_walk_rad_s_sqrt_s: float = 1e-4
    init_q_var: float = 1e-2
    init_bias_var: float = 3e-4
    gravity_m_s2: float = 9.81

    @classmethod
    def from_dict(cls, params: dict[str, Any]) -> Wb3Params:
        known = {f.name for f in fields(cls)}
        unknown = set(params) - known
        if unknown:
            raise ImubenchError(f"unknown WB-3 filter parameters {sorted(unknown)}: expected some of {sorted(known)}")
        p = replace(cls(), **params)
        for f in fields(cls):
            v = getattr(p, f.name)
            if f.name != "adaptive" and not (isinstance(v, int | float) and not isinstance(v, bool) and v > 0 and math.isfinite(v)):
                raise ImubenchError(f"WB-3 filter parameter {f.name} must be a positive number, got {v!r}")
        return p

    def window(self, dt_s: float) -> int:
        """Eq. 12's N for samples ``dt_s`` apart: the window holds N + 1 samples."""
        return max(1, int(round(self.acc_window_s / dt_s)))


@dataclass
class Wb3State:
    """Everything the filter carries from one sample to the next; copy it to restore a run.

    Attributes:
        x: [q (4), b (3)].
        P: 7 x 7 covariance.
        n_window: eq. 12's N (the window holds N + 1 samples).
        acc_norms: the last accelerometer norms (g), newest last, at most N + 1.
        n: samples processed (the first one only initialises and updates).
    """

    x: FloatArray
    P: FloatArray
    n_window: int
    acc_norms: FloatArray = field(default_factory=lambda: np.empty(0))
    n: int = 0

    def copy(self) -> Wb3State:
        return Wb3State(self.x.copy(), self.P.copy(), self.n_window, self.acc_norms.copy(), self.n)


def quat_left(q: FloatArray) -> FloatArray:
    """``Q_L(q)``: ``q * p = Q_L(q) p``."""
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def quat_right(p: FloatArray) -> FloatArray:
    """``Q_R(p)``: ``q * p = Q_R(p) q``."""
    w, x, y, z = p
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


def attitude_covariance(q: FloatArray, P_qq: FloatArray) -> FloatArray:  # noqa: N803 - Kalman names
    """The covariance of the attitude error (rad^2, (3, 3) or (T, 3, 3)) from the quaternion block ``P_qq`` of the
    state's covariance at ``q = q_nwu_sensor`` ((4,) or (T, 4)): the error ``d`` with ``q_true^-1 * q = exp(d)``, in
    sensor coordinates. A small error is ``q - q_true = 0.5 Q_L(q)[:, 1:] d``, so its covariance is
    ``4 Xi^T P_qq Xi`` with ``Xi = Q_L(q)[:, 1:]`` (the part of ``P_qq`` along ``q``, the norm, drops out)."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:  # one sample (the filterpy reference's every step): five times faster than the stacked form
        xi = quat_left(q)[:, 1:]
        return 4.0 * xi.T @ np.asarray(P_qq, dtype=float) @ xi
    w, x, y, z = np.moveaxis(q, -1, 0)
    xi = np.stack([np.stack([-x, -y, -z], -1), np.stack([w, -z, y], -1), np.stack([z, w, -x], -1), np.stack([-y, x, w], -1)], -2)
    return 4.0 * np.swapaxes(xi, -1, -2) @ np.asarray(P_qq, dtype=float) @ xi


def delta_quat(v: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """``dq = exp(v dt / 2)`` for a body rate ``v`` (rad/s) and its Jacobian ``d dq / d v`` (4 x 3)."""
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    th = 0.5 * n * dt
    if th < 1e-4:  # series: sin(th)/n and (cos(th) dt/2 - sin(th)/n)/n^2 without 0/0
        s = 0.5 * dt * (1.0 - th * th / 6.0)
        c2 = -(dt**3) / 24.0
    else:
        s = math.sin(th) / n
        c2 = (math.cos(th) * 0.5 * dt - s) / (n * n)
    dq = np.array([math.cos(th), s * v[0], s * v[1], s * v[2]])
    jac = np.empty((4, 3))
    jac[0] = -0.5 * dt * s * v
    jac[1:] = s * np.eye(3) + c2 * np.outer(v, v)
    return dq, jac


def predict(x: FloatArray, gyr: FloatArray, dt: float, p: Wb3Params) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Propagated state, its Jacobian ``F`` (7 x 7) and the process noise ``Q`` (7 x 7)."""
    q, b = x[:4], x[4:]
    dq, jac = delta_quat(gyr - b, dt)
    x_new = np.concatenate([quat_left(q) @ dq, b])
    F = np.eye(7)
    F[:4, :4] = quat_right(dq)
    G = quat_left(q) @ jac  # d q+ / d gyro; d q+ / d b = -G
    F[:4, 4:] = -G
    Q = np.zeros((7, 7))
    Q[:4, :4] = p.gyro_noise_rad_s**2 * (G @ G.T)
    Q[4:, 4:] = p.bias_walk_rad_s_sqrt_s**2 * dt * np.eye(3)
    return x_new, F, Q


def h_up(x: FloatArray) -> FloatArray:
    """``C g``: the earth's up axis in sensor coordinates (gravity in g as an accelerometer reads it)."""
    w, qx, qy, qz = x[:4]
    return np.array([2 * (qx * qz - w * qy), 2 * (qy * qz + w * qx), w * w - qx * qx - qy * qy + qz * qz])


def jac_up(x: FloatArray) -> FloatArray:
    """``d h_up / d x`` (3 x 7)."""
    w, qx, qy, qz = x[:4]
    H = np.zeros((3, 7))
    H[:, :4] = 2 * np.array([[-qy, qz, -w, qx], [qx, w, qz, qy], [w, -qx, -qy, qz]])
    return H


def h_north(x: FloatArray) -> FloatArray:
    """``C [1, 0, 0]``: magnetic north (earth x) in sensor coordinates."""
    w, qx, qy, qz = x[:4]
    return np.array([w * w + qx * qx - qy * qy - qz * qz, 2 * (qx * qy - w * qz), 2 * (qx * qz + w * qy)])


def jac_north(x: FloatArray) -> FloatArray:
    """``d h_north / d x`` (3 x 7)."""
    w, qx, qy, qz = x[:4]
    H = np.zeros((3, 7))
    H[:, :4] = 2 * np.array([[w, qx, -qy, -qz], [-qz, qy, qx, -w], [qy, qz, w, qx]])
    return H


def horizontal_north(mag: FloatArray, x: FloatArray) -> FloatArray | None:
    """The measured field's part orthogonal to the estimated up axis, normalised (None if too small)."""
    up = h_up(x)
    up = up / np.linalg.norm(up)
    m = mag - (mag @ up) * up
    n = np.linalg.norm(m)
    if not n > 1e-3 * np.linalg.norm(mag):
        return None
    return m / n


def acc_variance(norms_g: FloatArray, p: Wb3Params) -> float:
    """Eq. 12 over the window's accelerometer norms (g), or the fixed variance."""
    if not p.adaptive:
        return p.acc_var_g2
    return max(float(np.mean((norms_g - 1.0) ** 2)), p.acc_var_floor_g2)


def initial_state(acc: FloatArray, mag: FloatArray | None, p: Wb3Params, dt_s: float) -> Wb3State:
    """Tilt from the first accelerometer sample, heading from the first magnetometer sample (TRIAD).

    ``dt_s`` (the sample interval) sizes eq. 12's window.
    """
    up = acc / np.linalg.norm(acc)
    if mag is not None:
        north = mag - (mag @ up) * up
    else:  # 6D: heading arbitrary, the sensor's x (or y) axis levelled
        ref = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        north = ref - (ref @ up) * up
    if not np.linalg.norm(north) > 1e-6:
        raise ImubenchError("the first magnetometer sample is parallel to gravity: no heading to start from")
    north /= np.linalg.norm(north)
    r = np.vstack([north, np.cross(up, north), up])  # rows: earth x, y, z in sensor coordinates = R(q_earth_sensor)
    q = from_matrix(r)
    P = np.diag([p.init_q_var] * 4 + [p.init_bias_var] * 3)
    return Wb3State(np.concatenate([q, np.zeros(3)]), P, p.window(dt_s), np.empty(0), 0)
