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
    """Joseph-form EKF update with R = r I (3-D measurement); returns the NIS."""
    for i in range(7):
        for j in range(3):
            acc = 0.0
            for m in range(7):
                acc += P[i, m] * H[j, m]
            PHT[i, j] = acc
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for m in range(7):
                acc += H[i, m] * PHT[m, j]
            S[i, j] = acc + (r if i == j else 0.0)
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
            acc = 0.0
            for m in range(3):
                acc += PHT[i, m] * SI[m, j]
            K[i, j] = acc
    for j in range(3):
        y[j] = z[j] - h[j]
    for i in range(7):
        acc = 0.0
        for j in range(3):
            acc += K[i, j] * y[j]
        x[i] += acc
    for i in range(7):
        for j in range(7):
            acc = 0.0
            for m in range(3):
                acc += K[i, m] * H[m, j]
            IKH[i, j] = (1.0 if i == j else 0.0) - acc
    for i in range(7):  # T1 = IKH P
        for j in range(7):
            acc = 0.0
            for m in range(7):
                acc += IKH[i, m] * P[m, j]
            T1[i, j] = acc
    for i in range(7):  # P = T1 IKH^T + r K K^T
        for j in range(7):
            acc = 0.0
            for m in range(7):
                acc += T1[i, m] * IKH[j, m]
            kk = 0.0
            for m in range(3):
                kk += K[i, m] * K[j, m]
            P[i, j] = acc + r * kk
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
    QR = ((d0, -d1, -d2, -d3), (d1, d0, d3, -d2), (d2, -d3, d0, d1), (d3, d2, -d1, d0))
    F[:, :] = 0.0
    Q[:, :] = 0.0
    for i in range(7):
        F[i, i] = 1.0
    for i in range(4):
        for j in range(4):
            F[i, j] = QR[i][j]
        for j in range(3):
            F[i, 4 + j] = -G[i, j]
        for j in range(4):
            acc = 0.0
            for m in range(3):
                acc += G[i, m] * G[j, m]
            Q[i, j] = sg2 * acc
    for i in range(3):
        Q[4 + i, 4 + i] = sb2 * dt
    for i in range(4):
        x[i] = qn[i]
    for i in range(7):  # T1 = F P
        for j in range(7):
            acc = 0.0
            for m in range(7):
                acc += F[i, m] * P[m, j]
            T1[i, j] = acc
    for i in range(7):  # P = T1 F^T + Q
        for j in range(7):
            acc = 0.0
            for m in range(7):
                acc += T1[i, m] * F[j, m]
            P[i, j] = acc + Q[i, j]


@njit(cache=True)
def run_batch(dt, gyr, acc, mag, has_mag, n_before, x, P, window, n_norms, params):  # noqa: N803
    """Filter every sample; ``x``, ``P``, ``window`` are updated in place.

    ``params``: adaptive, acc_var_floor_g2, acc_var_g2, mag_var, gyro_noise_rad_s,
    bias_walk_rad_s_sqrt_s, gravity_m_s2. ``window`` holds the last ``n_norms``
    accelerometer norms (g) at its end, oldest first. Returns q, bias, acc_var,
    innovation_acc, innovation_mag, nis_acc, nis_mag and the final ``n_norms``.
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
    for k in range(n):
        if n_before + k > 0:
            _predict(x, P, gyr[k], dt[k], sg2, sb2, F, Q, G, J, T1, qn)
        for i in range(W - 1):
            window[i] = window[i + 1]
        window[W - 1] = math.sqrt(acc[k, 0] ** 2 + acc[k, 1] ** 2 + acc[k, 2] ** 2) / g0
        n_norms = min(n_norms + 1, W)
        if adaptive:
            tot = 0.0
            for i in range(W - n_norms, W):
                tot += (window[i] - 1.0) ** 2
            r = max(tot / n_norms, floor)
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
    return q_out, b_out, var_out, ia_out, im_out, na_out, nm_out, n_norms
