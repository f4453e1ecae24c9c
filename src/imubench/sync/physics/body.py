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
