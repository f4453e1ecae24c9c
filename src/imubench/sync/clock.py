"""What the clock fits of the fast and the physics methods share: the clock and its uncertainty (:class:`ClockFit`),
the gross offset from two rate magnitudes' masked cross-correlation (:func:`magnitude_offset`), and the windows
the offset's and the drift's uncertainties come from (:func:`window_index`, :func:`window_line_sigmas`), and the long-run
covariance of correlated residuals (:func:`bartlett_hac`). Pure numpy.

The clock: ``t_ref = offset_s + (1 + drift_ppm 1e-6) t_dev`` (seconds, ppm).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.core.rates import masked_ncc

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class RateCorrelation:
    """The gross clock offset from rate magnitudes (:func:`magnitude_offset`): the offset ``t_ref - t_dev``
    (seconds, drift 0) at the peak, the peak's NCC, and the whole curve it was read from (the offsets tried,
    seconds, and their NCC; ``-inf`` where too little overlapped): what the figures draw."""

    offset_s: float
    peak: float
    offsets_s: FloatArray = field(repr=False)
    ncc: FloatArray = field(repr=False)

    def curve(self) -> dict[str, FloatArray]:
        """The curve for :attr:`~imubench.sync.alignment.Alignment.curves` (``rate_correlation``)."""
        return {"offsets_s": self.offsets_s, "ncc": self.ncc}


@dataclass(frozen=True)
class ClockFit:
    """The clock: ``t_ref = offset_s + (1 + drift_ppm 1e-6) t_dev``, with 1-sigma uncertainties.

    ``drift_identifiable`` False means the recording cannot tell the drift apart from zero
    to ``drift_resolution_ppm``: ``drift_ppm`` is then 0 (held, not estimated).
    """

    offset_s: float
    drift_ppm: float
    offset_sigma_s: float
    drift_sigma_ppm: float
    drift_identifiable: bool
    peak_correlation: float
    n_windows: int
    #: the rate magnitudes' cross-correlation that gave the gross offset, where the fit started from it
    correlation: RateCorrelation | None = field(default=None, kw_only=True, compare=False, repr=False)
    #: per window: its centre (device time, s) and the clock offset ``t_ref - t_dev`` that fits it there, s
    windows: tuple[tuple[float, float], ...] = field(default=(), kw_only=True)


def window_index(t: FloatArray, n_windows: int) -> NDArray[np.intp]:
    """Each sample's window, 0 to ``n_windows - 1``, of ``n_windows`` equal stretches of the times ``t`` (the
    last sample in the last window): the windows of the clock fits, bootstraps and jackknifes."""
    edges = np.linspace(t[0], t[-1], n_windows + 1)
    return np.clip(np.searchsorted(edges, t, side="right") - 1, 0, n_windows - 1)


def magnitude_offset(xr: FloatArray, xd: FloatArray, base: float, fs: float, smooth_s: float, min_overlap: float,
                     sources: tuple[str, str], what: str, *, max_offset_s: float | None = None) -> RateCorrelation:
    """The clock offset at the peak of the masked NCC of two rate magnitudes on grids at ``fs`` (the
    reference's ``xr``, the device's ``xd``; ``base``: the reference grid's start minus the device
    grid's), refined below a sample by a parabola; the peak NCC; the curve. ``sources`` are the reference's and
    the device's (an error names the one at fault); ``what`` names the two together."""
    for x, source, name in ((xr, sources[0], "the reference"), (xd, sources[1], "the device")):
        known = int(np.isfinite(x).sum())
        if known < 10 * fs * smooth_s:
            raise ImubenchError(f"{name} has too few samples with a rate to synchronise ({known / fs:.2g} s of them)", source=source)
        if np.nanstd(x) < 1e-3:
            raise ImubenchError(f"{name} does not move (its rate magnitude is flat): nothing to synchronise on", source=source)
    shorter = min(np.isfinite(xr).sum(), np.isfinite(xd).sum())
    source = sources[1]
    lags, ncc = masked_ncc(xr, xd, int(min_overlap * shorter))
    if max_offset_s is not None:
        ncc = np.where(np.abs(base + lags / fs) <= max_offset_s, ncc, -np.inf)
    k = int(np.argmax(ncc))
    if not np.isfinite(ncc[k]):
        raise ImubenchError(f"{what} do not overlap enough to synchronise", source=source)
    frac = 0.0
    if 0 < k < len(ncc) - 1 and np.isfinite(ncc[k - 1]) and np.isfinite(ncc[k + 1]):
        a, b, c = ncc[k - 1], ncc[k], ncc[k + 1]
        frac = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) < 0 else 0.0
    return RateCorrelation(float(base + (lags[k] + frac) / fs), float(ncc[k]), base + lags / fs, ncc)


def window_line_sigmas(centres: FloatArray, offsets: FloatArray) -> tuple[float, float]:
    """1-sigma of the slope and of the mean of a line through windows' clock offsets (at their centres,
    seconds): the drift's and the offset's uncertainty from how the windows scatter; inf with under 4."""
    if len(offsets) < 4:
        return float("inf"), float("inf")
    tc = centres - centres.mean()
    slope, intercept = np.polyfit(tc, offsets, 1)
    resid = offsets - (intercept + slope * tc)
    s2 = float(resid @ resid) / (len(offsets) - 2)
    return float(np.sqrt(s2 / float(tc @ tc))), float(np.sqrt(s2 / len(offsets)))


def bartlett_hac(scores: FloatArray, lags: int) -> FloatArray:
    """The long-run covariance of a series of score vectors ``scores`` (N, p), in time order, whose neighbours are
    correlated: the Newey-West (Bartlett-kernel) sum ``G_0 + sum_k (1 - k / (lags + 1)) (G_k + G_k^T)`` of the
    lag-``k`` sums ``G_k = sum_n s_{n+k} s_n^T`` up to ``lags`` samples, (p, p). With ``lags`` 0 it is the sum of the
    outer products, the covariance of independent samples."""
    z = np.asarray(scores, dtype=float)
    cov = z.T @ z
    for k in range(1, min(int(lags), len(z) - 1) + 1):
        g = z[k:].T @ z[:-k]
        cov += (1.0 - k / (lags + 1.0)) * (g + g.T)
    return cov


def drift_flag(sigma_ppm: float, resolution_ppm: float) -> str:
    """The flag of a drift that the recording cannot measure (held at 0)."""
    return f"drift_not_identifiable: its uncertainty {sigma_ppm:.1f} ppm exceeds {resolution_ppm} ppm; held at 0"
