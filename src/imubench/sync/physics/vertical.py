"""The vertical: the rig's rests and gravity seen there by the accelerometer and by the reference."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.filters import runs
from imubench.core.resample import slerp_or_nan
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.physics.settings import PhysicsSettings

FloatArray = NDArray[np.float64]


def rests_of(tr: FloatArray, wr: FloatArray, settings: PhysicsSettings) -> list[tuple[float, float]]:
    """Reference-time intervals where the rig rests (smoothed rate below ``rest_rate_rad_s`` long enough)."""
    still = np.linalg.norm(wr, axis=1) < settings.rest_rate_rad_s  # NaN compares False: a gap is no rest
    out = []
    for a, b in runs(still):
        lo, hi = tr[a] + settings.rest_margin_s, tr[b - 1] - settings.rest_margin_s
        if hi - lo >= settings.rest_min_s - 2 * settings.rest_margin_s and hi > lo:
            out.append((float(lo), float(hi)))
    return out


def gravity_at_rest(reference: AttitudeSeries, imu: ImuSeries, rests, offset: float, drift: float, lat_acc: float):
    """Per rest: the accelerometer's mean direction (device frame) and the reference's up (L-frame)."""
    acc_dirs, up_ref = [], []
    for lo, hi in rests:
        t_dev = (np.array([lo, hi]) - offset) / (1.0 + drift * 1e-6) + lat_acc
        sel = (imu.t_s >= t_dev[0]) & (imu.t_s <= t_dev[1])
        if sel.sum() < 5:
            continue
        a = imu.acc_m_s2[sel].mean(axis=0)
        q = slerp_or_nan(reference, offset + (1.0 + drift * 1e-6) * (imu.t_s[sel] - lat_acc), 0.25)
        q = q[np.isfinite(q).all(axis=1)]
        if len(q) < 5:
            continue
        up = rot.to_matrix(rot.continuous(q)).transpose(0, 2, 1)[:, :, 2].mean(axis=0)  # R^T z: the world's up in the L-frame
        acc_dirs.append(a / np.linalg.norm(a))
        up_ref.append(up / np.linalg.norm(up))
    return np.array(acc_dirs).reshape(-1, 3), np.array(up_ref).reshape(-1, 3)
