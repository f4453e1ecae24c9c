"""The raw gyro against the reference body rate: the gyro's rates on a grid, its frame, and the gross-mistake check of
the rates (a reference or a gyro that do not turn as one rotation says)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from imubench.core.filters import gaussian_smooth
from imubench.core.rates import analysis_grid, body_rates
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.core.wahba import kabsch, least_excited, linear_map, nearest_rotation
from imubench.sync.physics.settings import PhysicsSettings

FloatArray = NDArray[np.float64]


def saturated_samples(gyr: FloatArray, fraction: float) -> NDArray[np.bool_]:
    """Samples where a gyro axis sits at a repeated extreme (a saturated sensor clips there)."""
    out = np.zeros(len(gyr), dtype=bool)
    for k in range(3):
        x = gyr[:, k]
        for extreme in (x.max(), x.min()):
            near = np.abs(x - extreme) <= fraction * max(abs(extreme), 1e-9)
            if near.sum() >= 3:
                out |= near
    return out


def gyro_rates(imu: ImuSeries, lat_gyr: FloatArray, t0: float, fs: float, settings: PhysicsSettings,
                keep: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """The gyro (rad/s, device frame) on the device-clock grid ``t0 + k / fs``, each axis's declared
    latency taken out of its stamps, smoothed by the Gaussian of the reference rates; NaN where too
    little is known (gaps, saturation)."""
    t = imu.t_s
    grid = analysis_grid(t, t0, fs, imu.source)
    n = len(grid)
    out = np.full((n, 3), np.nan)
    sigma = settings.smooth_s * fs
    for k in range(3):
        tk = t - lat_gyr[k]  # a sample stamped t measured the motion at t - latency
        v = np.interp(grid, tk[keep], imu.gyr_rad_s[keep, k], left=np.nan, right=np.nan)
        # unknown where the nearest kept samples are further apart than max_interval_s
        j = np.clip(np.searchsorted(tk[keep], grid), 1, max(int(keep.sum()) - 1, 1))
        span = tk[keep][j] - tk[keep][j - 1] if keep.sum() >= 2 else np.full(n, np.inf)
        known = np.isfinite(v) & (span <= settings.max_interval_s)
        num = gaussian_smooth(np.where(known, v, 0.0), sigma, mode="constant")
        den = gaussian_smooth(known.astype(float), sigma, mode="constant")
        out[:, k] = np.where(den >= 0.5, num / np.maximum(den, 1e-12), np.nan)
    return grid, out


def interp_columns(t_grid: FloatArray, values: FloatArray, t: FloatArray) -> FloatArray:
    """Linear interpolation of each column of ``values`` (sampled at the increasing times ``t_grid``) at ``t``; NaN outside."""
    return np.column_stack([np.interp(t, t_grid, values[:, k], left=np.nan, right=np.nan) for k in range(values.shape[1])])


@dataclass(frozen=True)
class PairedRates:
    """Paired rates: reference (grid ``tr``, rates ``wr``, their time derivative ``dwr``) and gyro
    (device-clock grid ``tg``, rates ``wg``)."""

    tr: FloatArray
    wr: FloatArray
    dwr: FloatArray
    tg: FloatArray
    wg: FloatArray


def wahba(w_ref: FloatArray, w_dev: FloatArray, weights: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``B`` (as a matrix) and the bias ``b`` of ``w_dev = B w_ref + b`` (weighted Kabsch; the centring
    takes out the bias)."""
    r, _ = kabsch(w_ref, w_dev[None], weights[None])
    mu_r = weights @ w_ref / weights.sum()
    mu_d = weights @ w_dev / weights.sum()
    return r[0], mu_d - r[0] @ mu_r


def gyro_frame(w_ref: FloatArray, w_dev: FloatArray, weights: FloatArray) -> FloatArray:
    """The gyro's frame (as a matrix ``B``) from rates that turn about every axis: the rotation of the polar
    decomposition of ``M`` in the weighted least-squares fit ``w_dev = M w_ref + b``.

    ``M`` carries the gyro's gains and non-orthogonality as well as its frame; the device frame is the
    orthonormal frame nearest its axes. A Wahba (Kabsch) fit would instead return a rotation that
    depends on how the motion is spread over the axes: by ``S_ij (l_j - l_i) / (l_i + l_j)`` for a
    symmetric misalignment ``S`` and rate scatter ``diag(l)``, 0.1-0.6 deg on the virtual lab's
    trial B, where this is 0.006-0.02 deg from the truth.
    """
    return nearest_rotation(linear_map(w_ref, w_dev, weights)[0])


#: What a gyro that measures a reference whose rates do not turn into its own with a proper rotation suggests.
LIKELY_CAUSES = ("the reference's quaternions in another order (x, y, z, w read as w, x, y, z) or conjugated (q_child_parent "
                 "read as q_parent_child), gyro axes swapped or one sign flipped, or a device from another recording")


def rate_mismatch(w_ref: FloatArray, w_dev: FloatArray, weights: FloatArray, settings: PhysicsSettings) -> tuple[str, ...]:
    """Why the gyro rates ``w_dev`` (device frame, rad/s) are not the reference body's rates ``w_ref`` (its
    frame) turned by one rotation: a general linear fit ``w_dev = M w_ref + b`` whose ``M`` mirrors
    (``det M < 0``: a handedness error), or a rotation fit that leaves more than
    ``max_relative_rate_residual`` of the gyro's motion unexplained. Empty when they agree.

    Only rates that turn about all three axes tell a mirror from a rotation (a motion about one
    axis, or in one plane, looks the same in a mirror through it): the determinant is read only
    where the smallest axis's RMS rate is at least ``single_axis_spread`` of the largest's."""
    if len(w_ref) < 10:
        return ()
    three_axes = least_excited(w_ref, weights) >= settings.single_axis_spread
    det = float(np.linalg.det(linear_map(w_ref, w_dev, weights)[0])) if three_axes else 1.0
    r_body, bias = wahba(w_ref, w_dev, weights)
    centred = w_dev - weights @ w_dev / weights.sum()
    moving = float(np.sqrt(weights @ np.sum(centred**2, axis=1) / weights.sum()))
    res = float(np.sqrt(weights @ np.sum((w_dev - bias - w_ref @ r_body.T) ** 2, axis=1) / weights.sum()))
    out = []
    if det < 0:
        out.append(f"rates_mirrored: the gyro's rates are the reference's mirrored (det {det:.2f} of the best linear map, +1 expected): "
                   "likely causes: " + LIKELY_CAUSES)
    elif moving > 0 and res / moving > settings.max_relative_rate_residual:
        out.append(f"rates_disagree: the best rotation between the gyro's rates and the reference's leaves {res / moving:.0%} of the "
                   f"gyro's motion unexplained ({res:.3f} of {moving:.3f} rad/s RMS; at most {settings.max_relative_rate_residual:.0%} "
                   "expected): likely causes: " + LIKELY_CAUSES)
    return tuple(out)


def synchronised_rates_check(reference: AttitudeSeries, imu: ImuSeries, settings: PhysicsSettings = PhysicsSettings()) -> tuple[str, ...]:
    """:func:`rate_mismatch` of ``imu``'s gyro (device frame) against ``reference`` (``q_refworld_refbody``) taken as
    they are, on one clock (a recording
    scored without an alignment: synchronised before): no clock is fitted, so it costs a few interpolations.
    Empty when the gyro turns as the reference does."""
    s = settings
    t0 = max(float(reference.t_s[0]), float(imu.t_s[0]))
    tr, wr = body_rates(reference, t0, s.rate_hz, s.smooth_s, s.max_interval_s)
    keep = ~saturated_samples(np.asarray(imu.gyr_rad_s), s.saturation_fraction)
    tg, wg = gyro_rates(imu, np.zeros(3), t0, s.rate_hz, s, keep)
    n = min(len(tr), len(tg))
    ok = np.isfinite(wr[:n]).all(axis=1) & np.isfinite(wg[:n]).all(axis=1) & (np.abs(tr[:n] - tg[:n]) < 0.5 / s.rate_hz)
    if ok.sum() < 10:
        return ()
    return rate_mismatch(wr[:n][ok], wg[:n][ok], np.ones(int(ok.sum())), s)
