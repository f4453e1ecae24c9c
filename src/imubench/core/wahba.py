"""Wahba's problem, batched: the weighted least-squares rotation (and translation) between two sets of
vectors, by SVD (Kabsch). The markers' rigid-body fit and the sync methods' gyro-frame fits share it;
and the general linear map between two sets of vectors with the rotation nearest it (its polar
decomposition's), for sensors whose axes are not orthogonal."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def kabsch(layout_b: ArrayLike, points_a: ArrayLike, weights: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Batched weighted least-squares rigid fit ``points_a ~= R_ab layout_b + t_a``.

    Args:
        layout_b: marker coordinates in the body frame b, shape (M, 3).
        points_a: measured positions in frame a, shape (T, M, 3) (NaN allowed where the
            weight is 0).
        weights: non-negative weights, shape (T, M); 0 for a missing marker.

    Returns:
        ``R_ab`` of shape (T, 3, 3) (proper rotations, det +1) and ``t_a`` of shape (T, 3).
        Frames whose weights sum to 0 get the identity and NaN translation.
    """
    b = np.asarray(layout_b, dtype=float)
    w = np.asarray(weights, dtype=float)
    a = np.where(w[..., None] > 0, np.asarray(points_a, dtype=float), 0.0)
    wsum = w.sum(axis=1)
    safe = np.where(wsum > 0, wsum, 1.0)
    ca = np.einsum("tm,tmi->ti", w, a) / safe[:, None]
    cb = np.einsum("tm,mi->ti", w, b) / safe[:, None]
    da = a - ca[:, None, :]
    db = b[None, :, :] - cb[:, None, :]
    h = (db * w[..., None]).transpose(0, 2, 1) @ da  # cross-covariance b -> a, (T, 3, 3)
    u, _, vt = np.linalg.svd(h)
    v, ut = vt.transpose(0, 2, 1), u.transpose(0, 2, 1)
    d = np.sign(np.linalg.det(v @ ut))
    d = np.where(d == 0, 1.0, d)
    v[:, :, 2] *= d[:, None]  # V S with S = diag(1, 1, d)
    r = v @ ut  # V S U^T
    t = ca - np.einsum("tij,tj->ti", r, cb)
    r[wsum <= 0] = np.eye(3)
    t[wsum <= 0] = np.nan
    return r, t


def linear_map(x: ArrayLike, y: ArrayLike, weights: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """``M`` (3, 3) and ``b`` (3,) of the weighted least-squares fit ``y ~= M x + b`` over rows of ``x`` and
    ``y`` (N, 3). Where ``x`` leaves a direction unexcited, the minimum-norm ``M``."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    root = np.sqrt(np.asarray(weights, dtype=float))[:, None]
    design = np.hstack([x, np.ones((len(x), 1))])
    coef, *_ = np.linalg.lstsq(design * root, y * root, rcond=None)
    return coef[:3].T, coef[3]


def nearest_rotation(mat: ArrayLike) -> FloatArray:
    """The proper rotation nearest ``mat`` (3, 3) in the Frobenius norm: its polar decomposition's rotation."""
    u, _, vt = np.linalg.svd(np.asarray(mat, dtype=float))
    return u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt


def least_excited(x: ArrayLike, weights: ArrayLike) -> float:
    """How evenly rows of ``x`` (N, 3) spread over three axes: the RMS about their weighted mean along the
    least excited principal axis over that along the most (0 for motion in a plane or about one axis, 1
    for every direction alike). A linear map, or a mirror, is determined only where it is not near 0."""
    x = np.asarray(x, dtype=float)
    w = np.asarray(weights, dtype=float)
    centred = x - w @ x / w.sum()
    scatter = np.linalg.eigvalsh((centred * w[:, None]).T @ centred)
    return float(np.sqrt(max(scatter[0], 0.0) / max(scatter[2], 1e-300)))
