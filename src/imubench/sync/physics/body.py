"""q_body: the gyro's frame, about a single motion axis pinned by gravity at rest, and its jackknife."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.wahba import nearest_rotation
from imubench.sync.clock import window_index
from imubench.sync.physics.clock import GyroFit
from imubench.sync.physics.gyro import gyro_frame, wahba
from imubench.sync.physics.settings import PhysicsSettings
from imubench.sync.physics.uncertainty import jackknife_deg

FloatArray = NDArray[np.float64]


def pin_about_axis(r_body: FloatArray, axis_ref: FloatArray, acc_dirs: FloatArray, up_ref: FloatArray) -> FloatArray:
    """``B`` turned about the device's motion axis so that gravity at rest lines up (a 1-D Wahba problem)."""
    a = r_body @ axis_ref
    a = a / np.linalg.norm(a)
    u = up_ref @ r_body.T  # where the current B puts the L-frame's up, device frame
    u = u - np.outer(u @ a, a)
    v = acc_dirs - np.outer(acc_dirs @ a, a)
    theta = math.atan2(float(np.sum(np.cross(u, v) @ a)), float(np.sum(u * v)))
    return rot.to_matrix(rot.from_rotvec(a * theta)) @ r_body


def jackknife_body(fit: GyroFit, settings: PhysicsSettings, axis_ref: FloatArray | None = None) -> float:
    """1-sigma of ``B`` (deg) by a delete-one-window jackknife of the gyro's frame (:func:`gyro_frame`; NaN
    with under 3 windows). With ``axis_ref`` (single-axis motion, where the rates fix only where ``B`` puts that axis) the
    spread of the axis's direction."""
    win = window_index(fit.u, settings.jackknife_windows)
    present = np.unique(win)
    if len(present) < 3:
        return float("nan")
    full = fit.r_body if axis_ref is not None else nearest_rotation(fit.m_gyro)
    q_full = rot.from_matrix(full)
    angles = []
    for k in present:
        keep = win != k
        if axis_ref is None:
            r = gyro_frame(fit.w_ref[keep], fit.w_dev[keep], fit.weights[keep])
            angles.append(rot.angle_between(rot.from_matrix(r), q_full))
        else:
            r = wahba(fit.w_ref[keep], fit.w_dev[keep], fit.weights[keep])[0]
            angles.append(math.acos(min(1.0, abs(float((r @ axis_ref) @ (fit.r_body @ axis_ref))))))
    return jackknife_deg(np.array(angles, dtype=float))


def body_model_error_deg(fit: GyroFit, at_least: int, rest_rate_rad_s: float) -> float:
    """A model error of the gyro fit's residual size in q_body (degrees, its 3-D RMS angle): the rotation about each
    principal axis of the reference's rates is told by the rates about the other two, so a residual of RMS ``e`` that
    repeats once per correlation time (:func:`~imubench.sync.physics.vertical.independent_looks`, at least ``at_least``
    looks) turns it by ``e / (their RMS) / sqrt(looks)``. The jackknife sees only what differs between windows; a gain,
    a non-orthogonality or a smoothing the linear model leaves out repeats in every one (BROAD: 0.1-0.5 deg per axis,
    where the same session's trials put q_body 0.11-0.25 deg apart).

    ``e`` is the residual beyond the sensors' noise: the residual's mean square less its mean square where the reference
    turns slower than ``rest_rate_rad_s`` (the gyro's and the reference's noise, which the jackknife counts already). The
    virtual lab's residual is that noise alone (0.0030 rad/s moving, 0.0029 at rest: a model error of 0), BROAD's moving
    residual 4-15 times its rest's. Without 50 samples at rest, the whole residual."""
    from imubench.sync.physics.vertical import independent_looks

    res = np.linalg.norm(fit.w_dev - fit.m_bias - fit.w_ref @ fit.m_gyro.T, axis=1)
    if len(res) < 10:
        return float("nan")
    still = np.linalg.norm(fit.w_ref, axis=1) < rest_rate_rad_s
    floor = float(np.mean(res[still] ** 2)) if still.sum() >= 50 else 0.0
    excess = math.sqrt(max(float(np.mean(res**2)) - floor, 0.0))
    vals = np.linalg.eigvalsh(fit.w_ref.T @ fit.w_ref / len(fit.w_ref))
    perp = np.sqrt(np.maximum([vals[1] + vals[2], vals[0] + vals[2], vals[0] + vals[1]], 1e-300))
    per_axis = excess / perp / math.sqrt(independent_looks(res, at_least))
    return float(np.degrees(np.sqrt(np.sum(per_axis**2))))
