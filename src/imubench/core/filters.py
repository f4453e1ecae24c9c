"""Zero-phase smoothing, and the runs and spans of a boolean signal (pure numpy).

:func:`gaussian_smooth` is ``scipy.ndimage.gaussian_filter1d`` (order 0, ``truncate=4``) for the two
boundary modes imubench uses; tests hold the two equal. It is written out because importing
``scipy.ndimage`` takes 0.15-0.35 s, longer than the fast method's whole fit of a 3-minute recording.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core.errors import ImubenchError

#: The kernel reaches this many standard deviations (scipy's default ``truncate``).
TRUNCATE = 4.0


def gaussian_kernel(sigma: float) -> NDArray[np.float64]:
    """The normalised Gaussian of std ``sigma`` samples over ``-r..r``, ``r = int(4 sigma + 0.5)``."""
    if not sigma > 0:
        raise ImubenchError(f"a Gaussian needs a positive standard deviation, got {sigma}")
    radius = int(TRUNCATE * float(sigma) + 0.5)
    x = np.arange(-radius, radius + 1, dtype=float)
    k = np.exp(-0.5 / (float(sigma) * float(sigma)) * x * x)
    return k / k.sum()


def gaussian_smooth(x: ArrayLike, sigma: float, *, axis: int = 0, mode: str = "constant") -> NDArray[np.float64]:
    """``x`` convolved along ``axis`` with :func:`gaussian_kernel` (same shape out). ``mode``: ``"constant"``
    (zeros beyond the ends) or ``"nearest"`` (the end values repeated), as in ``scipy.ndimage``."""
    if mode not in ("constant", "nearest"):
        raise ImubenchError(f"mode: expected 'constant' or 'nearest', got {mode!r}")
    arr = np.moveaxis(np.asarray(x, dtype=float), axis, 0)
    k = gaussian_kernel(sigma)
    r = len(k) // 2
    n = arr.shape[0]
    flat = arr.reshape(n, -1)
    out = np.empty_like(flat)
    for j in range(flat.shape[1]):
        col = flat[:, j]
        if mode == "nearest":
            padded = np.concatenate([np.full(r, col[0]), col, np.full(r, col[-1])]) if n else col
            out[:, j] = np.convolve(padded, k, mode="valid") if n else col
        else:
            full = np.convolve(col, k, mode="full") if n else col
            out[:, j] = full[r : r + n] if n else col
    return np.moveaxis(out.reshape(arr.shape), 0, axis)


def smooth_known(x: ArrayLike, known: ArrayLike, sigma: float) -> NDArray[np.float64]:
    """The Gaussian (:func:`gaussian_smooth`, ``sigma`` samples) of ``x`` (n, ...) along its first axis over the ``known``
    samples only (the kernel renormalised over them); NaN where under 99 % of the kernel's weight is on known ones."""
    arr, known = np.asarray(x, dtype=float), np.asarray(known, dtype=bool)
    flat = np.where(known[:, None], arr.reshape(len(arr), -1), 0.0)
    den = gaussian_smooth(known.astype(float), sigma)
    out = gaussian_smooth(flat, sigma, axis=0) / np.maximum(den, 1e-12)[:, None]
    out[den < 0.99] = np.nan
    return out.reshape(arr.shape)


def runs(flag: ArrayLike, min_length: int = 1) -> NDArray[np.int64]:
    """``(start, stop)`` index pairs (stop exclusive), shape (K, 2), of the runs of True in the 1-D ``flag``
    that are at least ``min_length`` samples long."""
    padded = np.concatenate([[False], np.asarray(flag, dtype=bool), [False]])
    out = np.flatnonzero(np.diff(padded.astype(np.int8))).reshape(-1, 2)
    return out[(out[:, 1] - out[:, 0]) >= min_length]


def spans(t: NDArray[np.float64], bad: NDArray[np.bool_], min_s: float, join_s: float = 0.0) -> tuple[tuple[float, float], ...]:
    """Runs of ``bad`` samples (times ``t``) lasting at least ``min_s``, as (start, end) seconds; runs less
    than ``join_s`` apart are one span."""
    joined: list[list[float]] = []
    for a, b in runs(bad):
        if joined and t[a] - joined[-1][1] <= join_s:
            joined[-1][1] = float(t[b - 1])
        else:
            joined.append([float(t[a]), float(t[b - 1])])
    return tuple((a, b) for a, b in joined if b - a >= min_s)
