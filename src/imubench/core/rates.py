"""Angular rates of attitude series on uniform grids, and the masked cross-correlation of two signals
with missing samples: what the clock fits of :mod:`imubench.sync` (and the figures drawn from them) share."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.filters import gaussian_smooth
from imubench.core.resample import slerp
from imubench.core.series import AttitudeSeries

FloatArray = NDArray[np.float64]


def analysis_grid(t_s: FloatArray, t0: float, fs: float, source: str) -> FloatArray:
    """The grid ``t0 + k / fs`` over ``t_s``, sized by the samples it covers, never by the time span alone: a
    span far longer than the samples account for (a clock jump of a day between two samples) is an error
    naming the jump, not a grid of billions of points."""
    dt = np.diff(t_s)
    covered = float(np.median(dt)) * len(t_s) if len(dt) else 0.0
    n = (t_s[-1] - t0) * fs
    if n > 2.0 * fs * covered + 10.0 * fs + 1000:
        k = int(np.argmax(dt)) + 1
        raise ImubenchError(
            f"the times span {t_s[-1] - t0:.6g} s, but {len(t_s)} samples at {float(np.median(dt)) * 1e3:.3g} ms cover "
            f"{covered:.6g} s: a jump of {dt[k - 1]:.6g} s before this sample (a clock reset, a paused recording) that no single "
            "clock line holds across; cut the recording there", source=source, sample=k)
    return t0 + np.arange(int(np.floor(n)) + 1) / fs


def body_rates(series: AttitudeSeries, t0: float, fs: float, smooth_s: float, max_interval_s: float) -> tuple[FloatArray, FloatArray]:
    """The grid ``t0 + k / fs`` (seconds) covering ``series``, and the body angular rate on it (rad/s, (n, 3):
    ``series``' child-frame coordinates).

    SLERP onto the grid, central differences (no half-sample delay), then a zero-phase
    Gaussian of std ``smooth_s`` per component, normalised over the known samples; NaN where
    too little is known (gaps, intervals over ``max_interval_s``).
    """
    grid = analysis_grid(series.t_s, t0, fs, series.source)
    n = len(grid)
    res = slerp(series, grid, max_interval_s=max_interval_s)
    w = np.zeros((n, 3))
    weight = np.zeros(n)
    if res.keep.sum() >= 3:
        idx = np.flatnonzero(res.keep)
        rates = rot.angular_rate(grid[idx], res.series.q_wxyz)
        inner = np.zeros(len(idx), bool)  # a central difference needs both grid neighbours
        inner[1:-1] = (idx[2:] - idx[:-2]) == 2
        w[idx[inner]] = rates[inner]
        weight[idx[inner]] = 1.0
    sigma = smooth_s * fs
    den = gaussian_smooth(weight, sigma, mode="constant")
    num = gaussian_smooth(w, sigma, axis=0, mode="constant")
    out = num / np.maximum(den, 1e-12)[:, None]
    out[den < 0.5] = np.nan
    return grid, out


def masked_ncc(x: FloatArray, y: FloatArray, min_count: int) -> tuple[FloatArray, FloatArray]:
    """NCC of ``x[j + l]`` with ``y[j]`` for every lag ``l`` (NaN samples carry no weight)."""
    wx, wy = np.isfinite(x).astype(float), np.isfinite(y).astype(float)
    xm = np.where(wx > 0, x - np.nanmean(x), 0.0)
    ym = np.where(wy > 0, y - np.nanmean(y), 0.0)
    n = len(x) + len(y)
    nfft = 1 << int(np.ceil(np.log2(n)))

    def corr(a, b):
        c = np.fft.irfft(np.fft.rfft(a, nfft) * np.conj(np.fft.rfft(b, nfft)), nfft)
        return np.concatenate([c[-(len(y) - 1):], c[: len(x)]]) if len(y) > 1 else c[: len(x)]

    lags = np.arange(-(len(y) - 1), len(x))
    num = corr(xm, ym)
    den = np.sqrt(np.maximum(corr(xm * xm, wy), 0) * np.maximum(corr(wx, ym * ym), 0))
    count = np.rint(corr(wx, wy))
    ncc = np.where((count >= min_count) & (den > 0), num / np.maximum(den, 1e-300), -np.inf)
    return lags, ncc
