"""The WB-3 EKF compiled with numba: the same arithmetic as :mod:`imubench.estimators.wb3_model`
run by the filterpy reference, over a whole recording in one call, without allocations in
the loop. Tests hold it equal to the reference to 1e-9 on every sample; ``bench/`` times it.

Compiled on first use and cached next to this file (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _update(x, P, z, h, H, r, PHT, S, SI, K, IKH, T1, y):  # noqa: N803 - Kalman names
    """Joseph-form EKF update with R = r I (3-D measurement); returns the NIS.

    ``H`` is nonzero in the quaternion's 4 columns only, so every product with it runs over 4, and
    ``(I - K H) P (I - K H)^T + r K K^T`` is ``T1 - (T1 H^T - r K) K^T`` with ``T1 = P - K (H P)``:
    the same algebra as the dense form, a third of its multiplications, and P kept symmetric.
    """
    for i in range(7):
        for j in range(3):
            PHT[i, j] = P[i, 0] * H[j, 0] + P[i, 1] * H[j, 1] + P[i, 2] * H[j, 2] + P[i, 3] * H[j, 3]
    for i in range(3):
        for j in range(3):
            S[i, j] = H[i, 0] * PHT[0, j] + H[i, 1] * PHT[1, j] + H[i, 2] * PHT[2, j] + H[i, 3] * PHT[3, j] + (r if i == j else 0.0)
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, hh, k = S[2, 0], S[2, 1], S[2, 2]
    det = a * (e * k - f * hh) - b * (d * k - f * g) + c * (d * hh - e * g)
    SI[0, 0] = (e * k - f * hh) / det
    SI[0, 1] = (c * hh - b * k) / det
    SI[0, 2] = (b * f - c * e) / det
    SI[1, 0] = (f * g - d * k) / det
    SI[1, 1] = (a * k - c * g) / det
    SI[1, 2] = (c * d - a * f) / det
    SI[2, 0] = (d * hh - e * g) / det
    SI[2, 1] = (b * g - a * hh) / det
    SI[2, 2] = (a * e - b * d) / det
    for i in range(7):
        for j in range(3):
            K[i, j] = PHT[i, 0] * SI[0, j] + PHT[i, 1] * SI[1, j] + PHT[i, 2] * SI[2, j]
    for j in range(3):
        y[j] = z[j] - h[j]
    for i in range(7):
        x[i] += K[i, 0] * y[0] + K[i, 1] * y[1] + K[i, 2] * y[2]
    for i in range(7):  # T1 = P - K (H P), and H P = (P H^T)^T as P is symmetric
        for j in range(7):
            T1[i, j] = P[i, j] - (K[i, 0] * PHT[j, 0] + K[i, 1] * PHT[j, 1] + K[i, 2] * PHT[j, 2])
    for i in range(7):  # PHT <- T1 H^T - r K
        for j in range(3):
            PHT[i, j] = T1[i, 0] * H[j, 0] + T1[i, 1] * H[j, 1] + T1[i, 2] * H[j, 2] + T1[i, 3] * H[j, 3] - r * K[i, j]
    for i in range(7):  # P = T1 - (T1 H^T - r K) K^T, symmetric
        for j in range(i, 7):
            v = 0.5 * ((T1[i, j] - (PHT[i, 0] * K[j, 0] + PHT[i, 1] * K[j, 1] + PHT[i, 2] * K[j, 2]))
                       + (T1[j, i] - (PHT[j, 0] * K[i, 0] + PHT[j, 1] * K[i, 1] + PHT[j, 2] * K[i, 2])))
            P[i, j] = v
            P[j, i] = v
    nis = 0.0
    for i in range(3):
        for j in range(3):
            nis += y[i] * SI[i, j] * y[j]
    return nis


@njit(cache=True)
def _normalise_q(x):
    n = math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3])
    for i in range(4):
        x[i] /= n


@njit(cache=True)
def _h_up(x, h, H):
    w, qx, qy, qz = x[0], x[1], x[2], x[3]
    h[0] = 2 * (qx * qz - w * qy)
    h[1] = 2 * (qy * qz + w * qx)
    h[2] = w * w - qx * qx - qy * qy + qz * qz
    H[:, :] = 0.0
    H[0, 0], H[0, 1], H[0, 2], H[0, 3] = -2 * qy, 2 * qz, -2 * w, 2 * qx
    H[1, 0], H[1, 1], H[1, 2], H[1, 3] = 2 * qx, 2 * w, 2 * qz, 2 * qy
    H[2, 0], H[2, 1], H[2, 2], H[2, 3] = 2 * w, -2 * qx, -2 * qy, 2 * qz


@njit(cache=True)
def _h_north(x, h, H):
    w, qx, qy, qz = x[0], x[1], x[2], x[3]
    h[0] = w * w + qx * qx - qy * qy - qz * qz
    h[1] = 2 * (qx * qy - w * qz)
    h[2] = 2 * (qx * qz + w * qy)
    H[:, :] = 0.0
    H[0, 0], H[0, 1], H[0, 2], H[0, 3] = 2 * w, 2 * qx, -2 * qy, -2 * qz
    H[1, 0], H[1, 1], H[1, 2], H[1, 3] = -2 * qz, 2 * qy, 2 * qx, -2 * w
    H[2, 0], H[2, 1], H[2, 2], H[2, 3] = 2 * qy, 2 * qz, 2 * w, 2 * qx


@njit(cache=True)
def _predict(x, P, gyr, dt, sg2, sb2, F, Q, G, J, T1, qn):
    w, qx, qy, qz = x[0], x[1], x[2], x[3]
    v0, v1, v2 = gyr[0] - x[4], gyr[1] - x[5], gyr[2] - x[6]
    n = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    th = 0.5 * n * dt
    if th < 1e-4:
        s = 0.5 * dt * (1.0 - th * th / 6.0)
        c2 = -(dt**3) / 24.0
    else:
        s = math.sin(th) / n
        c2 = (math.cos(th) * 0.5 * dt - s) / (n * n)
    d0, d1, d2, d3 = math.cos(th), s * v0, s * v1, s * v2
    # J = d dq / d v (4 x 3), G = Q_L(q) J
    v = (v0, v1, v2)
    for j in range(3):
        J[0, j] = -0.5 * dt * s * v[j]
        for i in range(3):
            J[1 + i, j] = c2 * v[i] * v[j] + (s if i == j else 0.0)
    QL = ((w, -qx, -qy, -qz), (qx, w, -qz, qy), (qy, qz, w, -qx), (qz, -qy, qx, w))
    for i in range(4):
        qn[i] = QL[i][0] * d0 + QL[i][1] * d1 + QL[i][2] * d2 + QL[i][3] * d3
        for j in range(3):
            G[i, j] = QL[i][0] * J[0, j] + QL[i][1] * J[1, j] + QL[i][2] * J[2, j] + QL[i][3] * J[3, j]
    # F = [[QR, -G], [0, I]] and Q = diag(sg2 G G^T, sb2 dt I): P' = F P F^T + Q by blocks (F[:4, :4] holds QR);
    # T1 = F P is needed in rows 0-3 only (rows 4-6 are P's), and P' is kept symmetric
    F[0, 0], F[0, 1], F[0, 2], F[0, 3] = d0, -d1, -d2, -d3
    F[1, 0], F[1, 1], F[1, 2], F[1, 3] = d1, d0, d3, -d2
    F[2, 0], F[2, 1], F[2, 2], F[2, 3] = d2, -d3, d0, d1
    F[3, 0], F[3, 1], F[3, 2], F[3, 3] = d3, d2, -d1, d0
    for i in range(4):
        x[i] = qn[i]
    for i in range(4):
        for j in range(7):
            T1[i, j] = (F[i, 0] * P[0, j] + F[i, 1] * P[1, j] + F[i, 2] * P[2, j] + F[i, 3] * P[3, j]
                        - G[i, 0] * P[4, j] - G[i, 1] * P[5, j] - G[i, 2] * P[6, j])
    for i in range(4):  # the quaternion block
        for j in range(i, 4):
            v = (T1[i, 0] * F[j, 0] + T1[i, 1] * F[j, 1] + T1[i, 2] * F[j, 2] + T1[i, 3] * F[j, 3]
                 - T1[i, 4] * G[j, 0] - T1[i, 5] * G[j, 1] - T1[i, 6] * G[j, 2]
                 + sg2 * (G[i, 0] * G[j, 0] + G[i, 1] * G[j, 1] + G[i, 2] * G[j, 2]))
            P[i, j] = v
            P[j, i] = v
    for i in range(4):  # the quaternion-bias block: (F P F^T)[i, 4 + j] = T1[i, 4 + j]
        for j in range(3):
            P[i, 4 + j] = T1[i, 4 + j]
            P[4 + j, i] = T1[i, 4 + j]
    for j in range(3):  # the bias block: P + Q
        P[4 + j, 4 + j] += sb2 * dt


@njit(cache=True)
def _attitude_cov(x, P, out):
    """``out`` = 4 Xi^T P_qq Xi, Xi = Q_L(q)[:, 1:]: the attitude error's covariance in sensor coordinates
    (:func:`imubench.estimators.wb3_model.attitude_covariance`)."""
    w, qx, qy, qz = x[0], x[1], x[2], x[3]
    xi = ((-qx, -qy, -qz), (w, -qz, qy), (qz, w, -qx), (-qy, qx, w))
    for a in range(3):
        for b in range(a, 3):
            v = 0.0
            for i in range(4):
                m = 0.0
                for j in range(4):
                    m += P[i, j] * xi[j][b]
                v += xi[i][a] * m
            out[a, b] = 4.0 * v
            out[b, a] = 4.0 * v


@njit(cache=True)
def run_batch(dt, gyr, acc, mag, has_mag, n_before, x, P, window, n_norms, params):  # noqa: N803
    """Filter every sample; ``x``, ``P``, ``window`` are updated in place.

    ``params``: adaptive, acc_var_floor_g2, acc_var_g2, mag_var, gyro_noise_rad_s,
    bias_walk_rad_s_sqrt_s, gravity_m_s2. ``window`` holds the last ``n_norms``
    accelerometer norms (g) at its end, oldest first. Returns q, bias, acc_var,
    innovation_acc, innovation_mag, nis_acc, nis_mag, the attitude error's covariance (sensor frame, rad^2)
    and the final ``n_norms``.
    """
    n = dt.shape[0]
    adaptive, floor, fixed, mag_var = params[0] > 0.5, params[1], params[2], params[3]
    sg2, sb2, g0 = params[4] ** 2, params[5] ** 2, params[6]
    W = window.shape[0]
    q_out = np.empty((n, 4))
    b_out = np.empty((n, 3))
    var_out = np.empty(n)
    ia_out = np.empty((n, 3))
    im_out = np.full((n, 3), np.nan)
    na_out = np.empty(n)
    nm_out = np.full(n, np.nan)
    cov_out = np.empty((n, 3, 3), dtype=np.float32)  # enough for a NEES, half the memory
    F = np.empty((7, 7))
    Q = np.empty((7, 7))
    G = np.empty((4, 3))
    J = np.empty((4, 3))
    T1 = np.empty((7, 7))
    qn = np.empty(4)
    PHT = np.empty((7, 3))
    S = np.empty((3, 3))
    SI = np.empty((3, 3))
    K = np.empty((7, 3))
    IKH = np.empty((7, 7))
    y = np.empty(3)
    h = np.empty(3)
    H = np.empty((3, 7))
    z = np.empty(3)
    # eq. 12's window as a ring (the oldest norm at ring[(pos - count) % W]) with a running sum of (|a| - 1)^2,
    # summed afresh every W samples so that its rounding cannot build up
    ring = np.empty(W)
    count = n_norms
    for i in range(count):
        ring[i] = window[W - count + i]
    pos = count % W
    tot = 0.0
    for i in range(count):
        tot += (ring[i] - 1.0) ** 2
    since = 0
    for k in range(n):
        if n_before + k > 0:
            _predict(x, P, gyr[k], dt[k], sg2, sb2, F, Q, G, J, T1, qn)
        val = math.sqrt(acc[k, 0] ** 2 + acc[k, 1] ** 2 + acc[k, 2] ** 2) / g0
        if count < W:
            count += 1
        else:
            tot -= (ring[pos] - 1.0) ** 2
        ring[pos] = val
        tot += (val - 1.0) ** 2
        pos = (pos + 1) % W
        since += 1
        if since >= W:
            tot = 0.0
            for i in range(count):
                tot += (ring[i] - 1.0) ** 2
            since = 0
        if adaptive:
            r = max(max(tot, 0.0) / count, floor)
        else:
            r = fixed
        for i in range(3):
            z[i] = acc[k, i] / g0
        _h_up(x, h, H)
        na_out[k] = _update(x, P, z, h, H, r, PHT, S, SI, K, IKH, T1, y)
        for i in range(3):
            ia_out[k, i] = y[i]
        _normalise_q(x)
        if has_mag:
            _h_up(x, h, H)
            un = math.sqrt(h[0] ** 2 + h[1] ** 2 + h[2] ** 2)
            mu = (mag[k, 0] * h[0] + mag[k, 1] * h[1] + mag[k, 2] * h[2]) / un
            mnorm = math.sqrt(mag[k, 0] ** 2 + mag[k, 1] ** 2 + mag[k, 2] ** 2)
            for i in range(3):
                z[i] = mag[k, i] - mu * h[i] / un
            zn = math.sqrt(z[0] ** 2 + z[1] ** 2 + z[2] ** 2)
            if zn > 1e-3 * mnorm:
                for i in range(3):
                    z[i] /= zn
                _h_north(x, h, H)
                nm_out[k] = _update(x, P, z, h, H, mag_var, PHT, S, SI, K, IKH, T1, y)
                for i in range(3):
                    im_out[k, i] = y[i]
                _normalise_q(x)
        for i in range(4):
            q_out[k, i] = x[i]
        for i in range(3):
            b_out[k, i] = x[4 + i]
        var_out[k] = r
        _attitude_cov(x, P, cov_out[k])
    oldest = (pos - count) % W
    for i in range(count):
        window[W - count + i] = ring[(oldest + i) % W]
    return q_out, b_out, var_out, ia_out, im_out, na_out, nm_out, cov_out, count


def read_only(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a``: the kernel's samples are all alike whoever made them (the series' frozen arrays, a
    caller's own, the zeros in place of a magnetometer), so numba compiles and caches one kernel for them all."""
    view = a.view()
    view.flags.writeable = False
    return view


def compile_ahead() -> None:
    """Compile (or load from the cache) :func:`run_batch` for the inputs :func:`imubench.estimators.wb3.run` gives it:
    read-only samples (:func:`read_only`), a writable state, Python bools and ints (a test holds the two to one kernel).
    The install runs it (``build_backend/``), so that the first WB-3 estimate after installing does not wait for numba;
    it needs numpy and numba only."""
    n = 2
    samples = [read_only(a) for a in (np.full(n, 0.01), np.zeros((n, 3)), np.tile([0.0, 0.0, 9.81], (n, 1)), np.zeros((n, 3)))]
    x = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    run_batch(*samples, False, 0, x, np.eye(7) * 1e-4, np.zeros(31), 0, np.array([1.0, 1e-4, 1e-3, 1e-2, 1e-3, 1e-5, 9.81]))
