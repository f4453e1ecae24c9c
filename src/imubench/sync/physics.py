"""The physics method: every alignment parameter from the raw sensors and the reference, none from
the estimator's output, so that the score is the estimator's whole error (its mean heading error
and its lag included).

Model, as for every method: ``q_ref(t_ref) = A q_dev(t_dev) B``, ``t_ref = offset + (1 + drift) t_dev``
(``A = q_world``, ``B = q_body``, :class:`~imubench.sync.alignment.Alignment`). Here

1. **Clock and q_body from the gyro.** A gyro measures ``w_dev = B w_ref + b`` (``w_ref``: the
   reference body's rate, from its attitude; ``b``: the gyro bias). The gyro's own delay (its
   low-pass filters' group delay) cannot be told apart from a clock offset by any data: the
   device's *declared* latency is taken out of the gyro's stamps before fitting (and named in
   the result), so what is left of the delay is the estimator's, and stays in the score. Both
   rates are smoothed by the same zero-phase Gaussian; the clock comes from the cross-correlation
   of the rate magnitudes (frame invariant), then a robust fit of offset and drift on the rate
   vectors, alternated with a Wahba (Kabsch) fit of ``B`` and ``b``.
2. **q_body about a single motion axis from gravity.** When the motion turns about one axis, rates
   leave the rotation about it open; the accelerometer at rest (gravity, ``f_dev = B up_ref``)
   pins it. At rest everywhere the off-centre sensors feel no centripetal or tangential
   acceleration.
3. **q_world from the vertical and the field.** The reference world's +z is up. The magnetometer
   measures ``m_dev = B R_ref(t)^T m_world + h`` (``h``: the hard-iron residual): linear in the
   field ``m_world`` and ``h``, solved together by least squares with a Gaussian prior on ``h``
   (``hard_iron_prior_uT``). North is the field's horizontal part; ``A`` is the estimator's
   declared earth convention (``enu``, ``ned``, ``nwu``, from its frame name) built on these
   two directions. An estimator without a magnetometer has no physical heading: its heading
   angle alone is fitted to the attitudes (flagged), its tilt still from physics.

A single-axis motion leaves the field's component along the motion axis and the hard-iron
residual along it indistinguishable: the prior decides, and the result says so
(``field_axis_unobservable``). A rotation-rich recording of the same rig fixes it (a rig
calibration).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.filters import gaussian_smooth, runs
from imubench.core.latency import parse_latency
from imubench.core.rates import analysis_grid, body_rates
from imubench.core.resample import slerp_or_nan
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.core.wahba import kabsch, least_excited, linear_map, nearest_rotation
from imubench.sync.alignment import Alignment
from imubench.sync.fast import ClockFit, drift_flag, magnitude_offset, window_index, window_line_sigmas
from imubench.sync.methods import AlignMethod, AlignRequest, Fit, settings_of
from imubench.sync.rig import Rig

FloatArray = NDArray[np.float64]

#: Below this information per sample (an eigenvalue of the field fit's normal matrix, over the
#: sample count; a direction the data determine has 0.1-2) the data do not count.
WEAK_INFORMATION = 1e-3


@dataclass(frozen=True)
class PhysicsSettings:
    """Settings of the physics method (seconds, rad/s, microtesla, ppm).

    Attributes:
        rate_hz: the uniform grid both angular rates are compared on.
        smooth_s: std of the Gaussian applied to both rates.
        max_interval_s: longest sample interval interpolated across.
        min_overlap: least overlap of the two recordings, as a fraction of the shorter.
        rest_rate_rad_s: below this (smoothed) reference rate the rig is at rest ...
        rest_min_s: ... for at least this long.
        rest_margin_s: trimmed from both ends of a rest before averaging the accelerometer.
        hard_iron_prior_uT: std of the Gaussian prior on each axis of the magnetometer's offset.
        max_samples: at most this many samples in each fit, evenly strided.
        n_windows: windows for the uncertainties (clock windows, jackknife of the rotations).
        drift_resolution_ppm: a drift with a larger uncertainty is not identifiable (held at 0).
        single_axis_spread: below this spread of rotation axes the motion is single-axis.
        saturation_fraction: gyro samples within this fraction of an axis's extreme, where that
            extreme repeats, are taken as saturated and left out.
        iterations: alternations of the clock fit and the Wahba fit.
        misalignment_prior_deg: the stated misalignment of a sensor's axes (RMS per axis pair): a
            direction one sensor alone measures is off by this about each perpendicular axis, a frame
            fitted to many directions by its rotation part (this over sqrt 2). It sets the
            uncertainty of what one sensor alone determines (single-axis motion), and how far the
            magnetometer's frame may turn from the gyro's. The device frame is the gyro's (the
            orthonormal frame nearest its axes, :func:`gyro_frame`): on rotation-rich motion it
            carries no misalignment of its own.
        min_field_spread: below this spread of the field's directions in the device frame (the
            smallest eigenvalue of their scatter; free rotation gives 0.03-0.1, BROAD's slow
            translation 0.000) the magnetometer's own frame is not fitted: the field is seen from
            too few sides to tell its direction from a hard-iron offset.
        frame_agreement_sigmas: the gyro's and the magnetometer's frames (two measurements of
            ``q_body``) that differ by more than this many of their combined 1-sigma fail the
            alignment: one of them (usually the field: a magnet near the path, a hard iron that
            moved) does not measure the rig. They are never averaged then.
        max_field_heading_deg: the field is disturbed where its heading in the reference world
            varies with position (or, without positions, over time) by more than this (95th
            percentile). BROAD: 1.0-1.3 deg undisturbed, 7.2 with a magnet near the path.
        field_smooth_s: the time scale the field's variation over time is judged on.
        rate_span_smooth_s, min_rate_mismatch_rad_s, rate_mismatch_factor: a span at least the first long
            where the reference's rate differs from the gyro's by more than the second and than the third
            times the median difference is not the rig's motion (:func:`reference_rate_spans`: gap-filled
            mocap). BROAD: the median 0.006-0.023 rad/s, none over the limit.
        offset_window_s, max_offset_change_uT: the magnetometer's residual is averaged over windows
            this long; a step between the windows' means beyond the limit (where the two sides of one
            split differ most) is a hard iron that changed (BROAD: 0.7-1.0 uT undisturbed, 3.1 on slow
            translation; the virtual lab's attached 8.4 uT: 7.8).
        max_north_deg: a north (``q_world``'s heading) whose 1-sigma is larger is not identified.
        max_body_deg: a ``q_body`` whose 1-sigma is larger is not identified.
        max_mag_delay_sigma_s, mag_delay_flag_s: the magnetometer's delay against the gyro, beyond the
            declared latency, is measured on rotation-rich motion (:func:`_mag_delay`) where its 1-sigma
            is at most the first; more than the second (and 3 sigma) is flagged (``mag_delay``) with the
            move of north it would make, and never applied: a field that varies along the path mimics a
            delay, and the estimator sees the same late samples. Declaring it is the user's choice.
        max_relative_rate_residual: the gyro's motion (RMS of its rates about their mean) that the
            rotation fit may leave unexplained; more is a gross error (quaternion order, conjugation,
            axis swaps: :func:`rate_mismatch`).
    """

    rate_hz: float = 100.0
    smooth_s: float = 0.05
    max_interval_s: float = 0.25
    min_overlap: float = 0.3
    rest_rate_rad_s: float = math.radians(2.0)
    rest_min_s: float = 0.5
    rest_margin_s: float = 0.1
    hard_iron_prior_uT: float = 2.0
    max_samples: int = 20000
    n_windows: int = 10
    drift_resolution_ppm: float = 20.0
    single_axis_spread: float = 0.05
    saturation_fraction: float = 0.002
    iterations: int = 4
    misalignment_prior_deg: float = 0.5
    min_field_spread: float = 0.01
    frame_agreement_sigmas: float = 3.0
    max_field_heading_deg: float = 3.0
    field_smooth_s: float = 1.0
    max_north_deg: float = 2.0
    max_body_deg: float = 2.0
    max_relative_rate_residual: float = 0.3
    max_mag_delay_sigma_s: float = 0.002
    mag_delay_flag_s: float = 0.002
    offset_window_s: float = 5.0
    rate_span_smooth_s: float = 0.1
    min_rate_mismatch_rad_s: float = 0.1
    rate_mismatch_factor: float = 10.0
    max_offset_change_uT: float = 4.0


def _saturated(gyr: FloatArray, fraction: float) -> NDArray[np.bool_]:
    """Samples where a gyro axis sits at a repeated extreme (a saturated sensor clips there)."""
    out = np.zeros(len(gyr), dtype=bool)
    for k in range(3):
        x = gyr[:, k]
        for extreme in (x.max(), x.min()):
            near = np.abs(x - extreme) <= fraction * max(abs(extreme), 1e-9)
            if near.sum() >= 3:
                out |= near
    return out


def _gyro_rates(imu: ImuSeries, lat_gyr: FloatArray, t0: float, fs: float, settings: PhysicsSettings,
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


def _interp(t_grid: FloatArray, values: FloatArray, t: FloatArray) -> FloatArray:
    """Linear interpolation of each column of ``values`` (on the uniform ``t_grid``) at ``t``; NaN outside."""
    return np.column_stack([np.interp(t, t_grid, values[:, k], left=np.nan, right=np.nan) for k in range(values.shape[1])])


@dataclass(frozen=True)
class _Rates:
    """Paired rates: reference (grid ``tr``, rates ``wr``, their time derivative ``dwr``) and gyro
    (device-clock grid ``tg``, rates ``wg``)."""

    tr: FloatArray
    wr: FloatArray
    dwr: FloatArray
    tg: FloatArray
    wg: FloatArray


def _wahba(w_ref: FloatArray, w_dev: FloatArray, weights: FloatArray) -> tuple[FloatArray, FloatArray]:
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


@dataclass(frozen=True)
class _GyroFit:
    offset_s: float
    drift_ppm: float
    r_body: FloatArray  # B as a matrix: w_dev = r_body w_ref + bias (Wahba)
    bias: FloatArray
    m_gyro: FloatArray  # the linear model the clock is fitted with: w_dev = m_gyro w_ref + m_bias
    m_bias: FloatArray
    u: FloatArray  # device times of the pairs used
    w_ref: FloatArray  # the reference rates there (L-frame), rad/s
    w_dev: FloatArray  # the gyro there (device frame), rad/s
    weights: FloatArray
    residual_rad_s: float


def _fit_gyro(r: _Rates, offset0: float, settings: PhysicsSettings, drift0: float | None = None) -> _GyroFit:
    """Alternate a robust Gauss-Newton fit of (offset, drift) and a linear fit of the gyro (:func:`~imubench.core.wahba.linear_map`),
    then a Wahba fit of (B, bias) on the synchronised pairs; with
    ``drift0`` the drift is held there."""
    known = np.isfinite(r.wg).all(axis=1)
    u_all = r.tg[known]
    g_all = r.wg[known]
    stride = max(1, int(np.ceil(len(u_all) / settings.max_samples)))
    u, g = u_all[::stride], g_all[::stride]
    u_mid = float(np.mean(u))
    offset, drift = offset0, (drift0 if drift0 is not None else 0.0)
    weights = np.ones(len(u))
    for _ in range(settings.iterations):
        tau = offset + (1.0 + drift * 1e-6) * u
        w = _interp(r.tr, r.wr, tau)
        ok = np.isfinite(w).all(axis=1)
        if ok.sum() < 10:
            raise ImubenchError("fewer than 10 gyro samples overlap the reference once synchronised")
        m_gyro, m_bias = linear_map(w[ok], g[ok], weights[ok])
        for _ in range(3):  # Gauss-Newton on (offset, drift) with the gyro's model held; robust (soft-L1) weights
            tau = offset + (1.0 + drift * 1e-6) * u
            w, dw = _interp(r.tr, r.wr, tau), _interp(r.tr, r.dwr, tau)
            ok = np.isfinite(w).all(axis=1) & np.isfinite(dw).all(axis=1)
            res = g[ok] - m_bias - w[ok] @ m_gyro.T
            jac = dw[ok] @ m_gyro.T  # d(model)/d(offset); d/d(drift) = that * u 1e-6
            norm = np.linalg.norm(res, axis=1)
            scale = max(float(np.median(norm)), 1e-6)
            weights = np.zeros(len(u))
            weights[ok] = 1.0 / np.sqrt(1.0 + (norm / scale) ** 2)
            wk = weights[ok]
            if drift0 is None:
                cols = np.stack([jac, jac * ((u[ok] - u_mid) * 1e-6)[:, None]], axis=-1)  # (N, 3, 2), drift about the middle
            else:
                cols = jac[..., None]
            hess = np.einsum("n,nip,niq->pq", wk, cols, cols)
            grad = np.einsum("n,nip,ni->p", wk, cols, res)
            step = np.linalg.solve(hess + 1e-12 * np.trace(hess) * np.eye(len(grad)), grad)
            # the model moves by +step: offset at the middle and drift
            offset += step[0]
            if drift0 is None:
                drift += step[1]
                offset -= step[1] * 1e-6 * u_mid  # step[0] was the offset at u_mid
    tau = offset + (1.0 + drift * 1e-6) * u
    w = _interp(r.tr, r.wr, tau)
    ok = np.isfinite(w).all(axis=1)
    r_body, bias = _wahba(w[ok], g[ok], weights[ok])
    m_gyro, m_bias = linear_map(w[ok], g[ok], weights[ok])
    res = np.linalg.norm(g[ok] - bias - w[ok] @ r_body.T, axis=1)
    return _GyroFit(float(offset), float(drift), r_body, bias, m_gyro, m_bias, u[ok], w[ok], g[ok], weights[ok],
                    float(np.sqrt(np.mean(res**2))))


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
    r_body, bias = _wahba(w_ref, w_dev, weights)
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


def reference_rate_spans(clock: GyroClock, settings: PhysicsSettings, gap_t_s: FloatArray = np.empty(0)) -> tuple[tuple[float, float], ...]:
    """Reference-time spans where the reference's rate is not the gyro's: the rate residual of the clock's
    fit, smoothed over a quarter of ``rate_span_smooth_s``, beyond ``min_rate_mismatch_rad_s`` and
    ``rate_mismatch_factor`` times the recording's median residual, for at least ``rate_span_smooth_s``. A span a
    mocap system filled across a gap (a spline between the markers' last and next positions) turns
    slower or otherwise than the rig did; the gyro saw what it did. Its rate may cross the gyro's
    on the way: runs within three smoothing scales of each other are one span. Samples near the reference's own
    gaps (``gap_t_s``, reference time: not scored, and their rates half made up) are left out."""
    fit = clock.fit
    if len(fit.u) < 10:
        return ()
    interval = float(np.median(np.diff(fit.u)))
    res = np.linalg.norm(fit.w_dev - fit.bias - fit.w_ref @ fit.r_body.T, axis=1)
    res_s = gaussian_smooth(res, settings.rate_span_smooth_s / 4 / max(interval, 1e-9))
    level = max(settings.min_rate_mismatch_rad_s, settings.rate_mismatch_factor * float(np.median(res)))
    t_ref = clock.offset_s + (1.0 + clock.drift_ppm * 1e-6) * fit.u
    bad = res_s > level
    if len(gap_t_s):
        j = np.clip(np.searchsorted(gap_t_s, t_ref), 1, len(gap_t_s) - 1) if len(gap_t_s) > 1 else np.zeros(len(t_ref), dtype=int)
        near = np.minimum(np.abs(t_ref - gap_t_s[j]), np.abs(t_ref - gap_t_s[np.maximum(j - 1, 0)]))
        bad &= near > 4 * settings.smooth_s + settings.rate_span_smooth_s
    return _spans(t_ref, bad, settings.rate_span_smooth_s, join_s=3 * settings.rate_span_smooth_s)  # a fill's rate may cross the gyro's


def synchronised_rates_check(reference: AttitudeSeries, imu: ImuSeries, settings: PhysicsSettings = PhysicsSettings()) -> tuple[str, ...]:
    """:func:`rate_mismatch` of ``imu``'s gyro (device frame) against ``reference`` (``q_refworld_refbody``) taken as
    they are, on one clock (a recording
    scored with ``--method none``: synchronised before): no clock is fitted, so it costs a few interpolations.
    Empty when the gyro turns as the reference does."""
    s = settings
    t0 = max(float(reference.t_s[0]), float(imu.t_s[0]))
    tr, wr = body_rates(reference, t0, s.rate_hz, s.smooth_s, s.max_interval_s)
    keep = ~_saturated(np.asarray(imu.gyr_rad_s), s.saturation_fraction)
    tg, wg = _gyro_rates(imu, np.zeros(3), t0, s.rate_hz, s, keep)
    n = min(len(tr), len(tg))
    ok = np.isfinite(wr[:n]).all(axis=1) & np.isfinite(wg[:n]).all(axis=1) & (np.abs(tr[:n] - tg[:n]) < 0.5 / s.rate_hz)
    if ok.sum() < 10:
        return ()
    return rate_mismatch(wr[:n][ok], wg[:n][ok], np.ones(int(ok.sum())), s)


def _window_offsets(r: _Rates, fit: _GyroFit, settings: PhysicsSettings) -> tuple[FloatArray, FloatArray]:
    """Per window of the recording: its centre (device time) and the offset that fits it best, with
    the rotations and drift held (for the clock's uncertainty)."""
    edges = np.linspace(fit.u[0], fit.u[-1], settings.n_windows + 1)
    centres, offsets = [], []
    for lo, hi in itertools.pairwise(edges):
        sel = (fit.u >= lo) & (fit.u < hi)
        if sel.sum() < 20:
            continue
        u, wts = fit.u[sel], fit.weights[sel]
        g = _interp(r.tg, r.wg, u)
        off = fit.offset_s
        for _ in range(3):
            tau = off + (1.0 + fit.drift_ppm * 1e-6) * u
            w, dw = _interp(r.tr, r.wr, tau), _interp(r.tr, r.dwr, tau)
            ok = np.isfinite(w).all(axis=1) & np.isfinite(dw).all(axis=1) & np.isfinite(g).all(axis=1)
            res = g[ok] - fit.m_bias - w[ok] @ fit.m_gyro.T
            jac = dw[ok] @ fit.m_gyro.T
            den = float(np.einsum("n,ni,ni->", wts[ok], jac, jac))
            if den <= 0:
                break
            off += float(np.einsum("n,ni,ni->", wts[ok], jac, res)) / den
        centres.append(0.5 * (lo + hi))
        offsets.append(off)
    return np.array(centres), np.array(offsets)


def _rests(tr: FloatArray, wr: FloatArray, settings: PhysicsSettings) -> list[tuple[float, float]]:
    """Reference-time intervals where the rig rests (smoothed rate below ``rest_rate_rad_s`` long enough)."""
    still = np.linalg.norm(wr, axis=1) < settings.rest_rate_rad_s  # NaN compares False: a gap is no rest
    out = []
    for a, b in runs(still):
        lo, hi = tr[a] + settings.rest_margin_s, tr[b - 1] - settings.rest_margin_s
        if hi - lo >= settings.rest_min_s - 2 * settings.rest_margin_s and hi > lo:
            out.append((float(lo), float(hi)))
    return out


def _gravity_at_rest(reference: AttitudeSeries, imu: ImuSeries, rests, offset: float, drift: float, lat_acc: float):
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


def _pin_about_axis(r_body: FloatArray, axis_ref: FloatArray, acc_dirs: FloatArray, up_ref: FloatArray) -> FloatArray:
    """``B`` turned about the device's motion axis so that gravity at rest lines up (a 1-D Wahba problem)."""
    a = r_body @ axis_ref
    a = a / np.linalg.norm(a)
    u = up_ref @ r_body.T  # where the current B puts the L-frame's up, device frame
    u = u - np.outer(u @ a, a)
    v = acc_dirs - np.outer(acc_dirs @ a, a)
    theta = math.atan2(float(np.sum(np.cross(u, v) @ a)), float(np.sum(u * v)))
    return rot.to_matrix(rot.from_rotvec(a * theta)) @ r_body


def _mag_pairs(reference: AttitudeSeries, imu: ImuSeries, offset: float, drift: float, lat_mag: float, settings: PhysicsSettings):
    """Magnetometer samples (device frame, uT) and the reference's world -> L-frame matrices at their times."""
    stride = max(1, int(np.ceil(len(imu.t_s) / settings.max_samples)))
    t_dev = imu.t_s[::stride]
    m = np.asarray(imu.mag_uT)[::stride]
    q = slerp_or_nan(reference, offset + (1.0 + drift * 1e-6) * (t_dev - lat_mag), settings.max_interval_s)
    ok = np.isfinite(q).all(axis=1)
    if ok.sum() < 20:
        raise ImubenchError("fewer than 20 magnetometer samples overlap the reference", source=imu.source)
    tau = offset + (1.0 + drift * 1e-6) * (t_dev - lat_mag)
    return t_dev[ok], m[ok], rot.to_matrix(q[ok]).transpose(0, 2, 1), tau[ok]


def _mag_delay(reference: AttitudeSeries, imu: ImuSeries, fit: _GyroFit, lat_mag: float, r_body: FloatArray,
               settings: PhysicsSettings, iterations: int = 3, max_samples: int = 5000) -> tuple[float, float, float]:
    """The magnetometer's delay (seconds) beyond its declared ``lat_mag``, against the gyro's clock, its
    1-sigma (delete-one jackknife over ``n_windows`` stretches), and north's heading (degrees) with it.

    A magnetometer sample stamped ``t`` that measured the field at ``t - d`` leaves the residual
    ``r = -d dp/dtau`` against the field model ``p(tau)`` (:func:`_field`): Gauss-Newton on ``d``,
    refitting the field each step. Rotation is what makes the delay visible; without it the
    1-sigma is large. BROAD's magnetometer lags its gyro by 11.1 +- 0.1 ms (trial 02) and
    11.3 +- 0.2 ms (07; its residual 3.2 -> 1.9 uT); north moves by -0.46 and -0.01 deg with it.
    """
    settings = replace(settings, max_samples=min(settings.max_samples, max_samples))
    delay, sigma, step_s = 0.0, math.inf, 0.01
    north = math.nan
    for _ in range(iterations):
        _, m, r_ref_t, tau = _mag_pairs(reference, imu, fit.offset_s, fit.drift_ppm, lat_mag + delay, settings)
        m_world, _, _, b_mag, res, _ = _field(m, r_ref_t, r_body, settings, own_frame=True)
        north = math.degrees(math.atan2(m_world[1], m_world[0]))
        ahead, behind = (slerp_or_nan(reference, tau + sign * step_s, settings.max_interval_s) for sign in (1.0, -1.0))
        ok = np.isfinite(ahead).all(axis=1) & np.isfinite(behind).all(axis=1)
        if ok.sum() < 20:
            return 0.0, math.inf, north
        turn = (rot.to_matrix(ahead[ok]).transpose(0, 2, 1) - rot.to_matrix(behind[ok]).transpose(0, 2, 1)) @ m_world
        grad = turn @ b_mag.T / (2.0 * step_s)  # dp/dtau, device frame, uT/s
        parts = np.array_split(np.arange(int(ok.sum())), settings.n_windows)
        num = np.array([np.sum(res[ok][k] * grad[k]) for k in parts])
        den = np.array([np.sum(grad[k] ** 2) for k in parts])
        if not den.sum() > 0:
            return 0.0, math.inf, north
        delay -= float(num.sum() / den.sum())
        leave_out = (num.sum() - num) / np.maximum(den.sum() - den, 1e-300)
        sigma = _jackknife(leave_out - leave_out.mean())
    _, m, r_ref_t, _ = _mag_pairs(reference, imu, fit.offset_s, fit.drift_ppm, lat_mag + delay, settings)
    m_world = _field(m, r_ref_t, r_body, settings, own_frame=True)[0]
    return delay, sigma, math.degrees(math.atan2(m_world[1], m_world[0]))


def _field_spread(m_dev: FloatArray) -> float:
    """How many sides the magnetometer saw the field from: the smallest eigenvalue of the scatter of its
    unit directions (device frame); 0 for a device that never turns, 1/3 for every direction alike."""
    norm = np.linalg.norm(m_dev, axis=1)
    d = m_dev / np.maximum(norm, 1e-9)[:, None]
    return float(np.linalg.eigvalsh(np.cov(d.T))[0]) if len(d) > 3 else 0.0


def _positions_at(reference: AttitudeSeries, tau: FloatArray) -> FloatArray | None:
    """The reference body's positions (metres) at reference times ``tau``, linear between known ones; None
    when the reference has none."""
    pos = reference.positions_m
    if pos is None:
        return None
    known = np.isfinite(pos).all(axis=1)
    if known.sum() < 10:
        return None
    t = reference.t_s[known]
    return np.column_stack([np.interp(tau, t, pos[known, k], left=np.nan, right=np.nan) for k in range(3)])


def _spans(t: FloatArray, bad: NDArray[np.bool_], min_s: float, join_s: float = 0.0) -> tuple[tuple[float, float], ...]:
    """Runs of ``bad`` samples (times ``t``) lasting at least ``min_s``, as (start, end) seconds; runs less
    than ``join_s`` apart are one span."""
    joined: list[list[float]] = []
    for a, b in runs(bad):
        if joined and t[a] - joined[-1][1] <= join_s:
            joined[-1][1] = float(t[b - 1])
        else:
            joined.append([float(t[a]), float(t[b - 1])])
    return tuple((a, b) for a, b in joined if b - a >= min_s)


@dataclass(frozen=True)
class FieldCheck:
    """Whether the magnetometer measured one fixed field (:func:`field_homogeneity`).

    Attributes:
        heading_p95_deg: the 95th percentile of the field's heading deviation in the reference world,
            degrees, judged ``against`` position (a gradient fitted to the reference's positions: a
            magnet fixed in the room) or over time (without positions).
        against: ``"against position"`` or ``"over time"``.
        offset_change_uT: the largest step of the magnetometer's offset (device frame), microtesla:
            the mean residual over windows of ``offset_window_s``, split where its two sides' means
            differ most. A hard iron on the device that changed (a magnet attached mid-trial) steps
            by its size there.
        spans_s: reference-time spans where the field is disturbed (either test).
    """

    heading_p95_deg: float
    against: str
    offset_change_uT: float
    spans_s: tuple[tuple[float, float], ...]

    def reasons(self, settings: PhysicsSettings) -> tuple[str, ...]:
        """Why north from this recording cannot be trusted (empty where the field is homogeneous)."""
        out = []
        if self.heading_p95_deg > settings.max_field_heading_deg:
            out.append(f"field_disturbed: the field's heading in the reference world varies by {self.heading_p95_deg:.1f} deg (95th "
                       f"percentile, {self.against}; at most {settings.max_field_heading_deg:g} in a homogeneous field): a magnet or iron "
                       "near the path")
        if self.offset_change_uT > settings.max_offset_change_uT:
            out.append(f"hard_iron_changed: the magnetometer's offset steps by {self.offset_change_uT:.1f} uT between windows of "
                       f"{settings.offset_window_s:g} s (at most {settings.max_offset_change_uT:g}): a magnet or iron "
                       "on the device that moved or was attached mid-recording")
        return tuple(out)

    def as_dict(self) -> dict[str, Any]:
        return {"field_heading_variation_deg": self.heading_p95_deg, "field_variation_against": self.against,
                "mag_offset_change_uT": self.offset_change_uT, "field_disturbed_spans_s": [list(sp) for sp in self.spans_s]}


def field_homogeneity(m_dev: FloatArray, r_ref_t: FloatArray, r_body: FloatArray, field_world: FloatArray, hard_iron: FloatArray,
                      tau: FloatArray, positions: FloatArray | None, settings: PhysicsSettings) -> FieldCheck:
    """How far the magnetometer samples ``m_dev`` (device frame, uT) are from one fixed field
    ``field_world`` (reference world) seen through ``B`` (``r_body``) and the reference (``r_ref_t``,
    world -> body matrices, at reference times ``tau``) with one offset ``hard_iron`` (device frame):
    the field's heading in the world against position (``positions``, metres, a gradient fitted to
    them) or, without positions, over time (smoothed over ``field_smooth_s``), and the offset's change
    between windows (:class:`FieldCheck`)."""
    world = np.einsum("nji,nj->ni", r_ref_t, (m_dev - hard_iron) @ r_body)  # R_ref B^T (m - h)
    mean = np.median(world, axis=0)
    heading0 = math.atan2(mean[1], mean[0])

    def off(v: FloatArray) -> FloatArray:
        return np.abs(np.degrees(np.angle(np.exp(1j * (np.arctan2(v[:, 1], v[:, 0]) - heading0)))))

    interval = float(np.median(np.diff(tau))) if len(tau) > 1 else 1.0
    smooth = np.column_stack([gaussian_smooth(world[:, k], settings.field_smooth_s / max(interval, 1e-9)) for k in range(3)])
    over_time = off(smooth)
    against = "over time"
    variation = float(np.percentile(over_time, 95))
    if positions is not None:
        known = np.isfinite(positions).all(axis=1)
        if known.sum() >= 100 and np.ptp(positions[known], axis=0).max() > 0.05:
            x = np.hstack([np.ones((int(known.sum()), 1)), positions[known] - positions[known].mean(axis=0)])
            coef, *_ = np.linalg.lstsq(x, world[known], rcond=None)
            variation = float(np.percentile(off(x @ coef), 95))
            against = "against position"
    bad = over_time > settings.max_field_heading_deg if variation > settings.max_field_heading_deg else np.zeros(len(tau), dtype=bool)
    # the offset: the residual's mean over windows, in the device frame
    residual = m_dev - hard_iron - np.einsum("ij,njk,k->ni", r_body, r_ref_t, field_world)
    win = np.floor((tau - tau[0]) / settings.offset_window_s).astype(np.int64)
    counts = np.bincount(win)
    sums = np.stack([np.bincount(win, weights=residual[:, k]) for k in range(3)], axis=1)
    full = counts >= max(10, 0.5 * counts.max())
    window_means = sums[full] / counts[full, None]
    # the offset's largest step: the split of the windows (two at least on each side) whose two sides' mean
    # offsets differ most (the fit's one offset sits between them, so each side's residual shows half of it)
    change, split = 0.0, 0
    for k in range(2, len(window_means) - 1):
        step = float(np.linalg.norm(window_means[:k].mean(axis=0) - window_means[k:].mean(axis=0)))
        if step > change:
            change, split = step, k
    if change > settings.max_offset_change_uT:  # the shorter side is the disturbed one
        windows = np.flatnonzero(full)
        moved = np.zeros(len(counts), dtype=bool)
        moved[windows[split:] if split >= len(windows) - split else windows[:split]] = True
        bad |= moved[win]
    return FieldCheck(variation, against, change, _spans(tau, bad, settings.field_smooth_s))


def _jackknife_mag_frame(t: FloatArray, m: FloatArray, r_ref_t: FloatArray, r_body: FloatArray, b_mag: FloatArray,
                         settings: PhysicsSettings) -> float:
    """1-sigma (deg) of the magnetometer's own frame by a delete-one-window jackknife of its fit."""
    win = window_index(t, settings.n_windows)
    stride = max(1, len(t) // 4000)
    q_full = rot.from_matrix(b_mag)
    start = _field(m[::stride], r_ref_t[::stride], r_body, settings, own_frame=True)[0]  # each window's fit starts from the whole's field
    angles = []
    for k in np.unique(win):
        keep = np.flatnonzero(win != k)[::stride]
        mat = _own_frame(m[keep], r_ref_t[keep], start)[1]
        angles.append(float(rot.angle_between(rot.from_matrix(nearest_rotation(mat)), q_full)))
    return _jackknife_deg(np.array(angles))


def _field(m: FloatArray, r_ref_t: FloatArray, r_body: FloatArray, settings: PhysicsSettings, *, own_frame: bool):
    """The field in the reference world and the hard-iron offset (device frame), microtesla.

    ``m`` are magnetometer samples (N, 3) and ``r_ref_t`` the reference's world -> L-frame matrices
    at their times (N, 3, 3).

    * ``own_frame`` (rotation-rich motion, where the magnetometer sees the field from every side):
      the linear model ``m_dev = M R_ref^T m_world + h`` with ``M`` a general matrix (the
      magnetometer's frame, gains and axis misalignment; its nearest rotation is the
      magnetometer's ``B``), fitted alternately with ``m_world`` (scale fixed by ``det M = 1``), so
      that the magnetometer's misalignment cannot bias north.
    * otherwise ``B`` is held (``r_body``) and ``m_dev = B R_ref^T m_world + h`` is linear, solved
      with a Gaussian prior on ``h``; directions the data barely see (a single-axis motion: the field
      along the axis against the offset along it) are left to the prior.

    Returns the field, the offset, the covariance of (field, offset) (noise and prior; not the
    jackknife), the magnetometer's ``B`` (as a matrix), the residuals (N, 3) and the normal matrix's
    eigenvalues per sample.
    """
    n = len(m)
    a_mat = r_body @ r_ref_t  # (N, 3, 3): m_dev = A m_world + h
    design = np.concatenate([a_mat, np.broadcast_to(np.eye(3), (n, 3, 3))], axis=2)  # (N, 3, 6)
    normal = np.einsum("nip,niq->pq", design, design)
    rhs = np.einsum("nip,ni->p", design, m)
    eig, vec = np.linalg.eigh(normal)
    seen = eig > WEAK_INFORMATION * n
    normal_seen = (vec * (eig * seen)) @ vec.T
    rhs_seen = vec @ ((vec.T @ rhs) * seen)
    sigma2 = 1.0
    for _ in range(2):  # the prior's weight is the noise variance over the prior variance
        prior = np.zeros((6, 6))
        prior[3:, 3:] = np.eye(3) * sigma2 / settings.hard_iron_prior_uT**2
        x = np.linalg.solve(normal_seen + prior, rhs_seen)
        res = m - np.einsum("nip,p->ni", design, x)
        sigma2 = max(float(np.mean(res**2)) * 3 * n / max(3 * n - 6, 1), 1e-12)
    cov = sigma2 * np.linalg.inv(normal_seen + prior)
    m_world, hard_iron, b_mag = x[:3], x[3:], r_body
    if own_frame:
        m_world, mat, hard_iron = _own_frame(m, r_ref_t, m_world)
        res = m - (r_ref_t @ m_world) @ mat.T - hard_iron
        b_mag = nearest_rotation(mat)
    return m_world, hard_iron, cov, b_mag, res, eig / n


def _own_frame(m: FloatArray, r_ref_t: FloatArray, m_world: FloatArray, iterations: int = 30) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The magnetometer's own linear model ``m = M R_ref^T m_world + h`` (``det M = 1``), alternately fitted from
    the start ``m_world``: the field (reference world), ``M`` and ``h`` (device frame), microtesla.

    Each half is a linear least-squares problem, solved by its normal equations; their sums over the
    samples are moments of ``r_ref_t`` and ``m`` taken once, so an iteration costs nothing per sample."""
    n = len(m)
    second = np.einsum("nab,ncd->abcd", r_ref_t, r_ref_t, optimize=True)  # sum of R^T_ab R^T_cd
    cross = np.einsum("nab,nc->abc", r_ref_t, m, optimize=True)  # sum of R^T_ab m_c
    r_sum, m_sum = r_ref_t.sum(axis=0), m.sum(axis=0)
    for _ in range(iterations):
        # M and h, with the field held: m = v M^T + h, v = R^T m_world
        v_sum = r_sum @ m_world
        gram = np.empty((4, 4))
        gram[:3, :3] = np.einsum("ajbk,j,k->ab", second, m_world, m_world)
        gram[:3, 3] = gram[3, :3] = v_sum
        gram[3, 3] = n
        coef = np.linalg.solve(gram, np.vstack([np.einsum("ajc,j->ac", cross, m_world), m_sum]))
        mat, hard_iron = coef[:3].T, coef[3]
        mat = mat / np.cbrt(np.linalg.det(mat))
        # the field, with M and h held: m - h = (M R^T) m_world
        normal = np.einsum("jk,jikl->il", mat.T @ mat, second)
        rhs = np.einsum("kj,jik->i", mat, cross) - np.einsum("kj,ji,k->i", mat, r_sum, hard_iron)
        new = np.linalg.solve(normal, rhs)
        moved = float(np.linalg.norm(new - m_world))
        m_world = new
        if moved < 1e-7:
            break
    return m_world, mat, hard_iron


def _heading_fit(reference: AttitudeSeries, device: AttitudeSeries, q_body: FloatArray, offset: float, drift: float,
                 q_tilt: FloatArray, max_interval_s: float) -> FloatArray:
    """The rotation about the reference vertical that best maps ``q_tilt q_dev q_body`` onto ``q_ref`` (a
    6D estimator's arbitrary heading): the average of the residuals, reduced to its twist about z."""
    q_ref = slerp_or_nan(reference, offset + (1.0 + drift * 1e-6) * device.t_s, max_interval_s)
    ok = np.isfinite(q_ref).all(axis=1)
    if ok.sum() < 10:
        raise ImubenchError("fewer than 10 device samples overlap the reference once synchronised", source=device.source)
    c = rot.multiply(q_ref[ok], rot.conjugate(rot.multiply(rot.multiply(q_tilt, device.q_wxyz[ok]), q_body)))
    mean = rot.mean_rotation(c)
    twist = np.array([mean[0], 0.0, 0.0, mean[3]])
    return rot.multiply(twist / np.linalg.norm(twist), q_tilt)


@dataclass(frozen=True)
class GyroClock(ClockFit):
    """The device clock from its raw gyro against the reference body rate (a :class:`ClockFit`), with the
    declared latency that was taken out, the flags, and the fit itself (rates, Wahba rotation, gyro
    bias) for what builds on it."""

    latency_s: dict[str, Any]
    flags: tuple[str, ...]
    fit: _GyroFit
    rates: _Rates
    saturated: int
    failure: tuple[str, ...] = ()


def gyro_clock(reference: AttitudeSeries, imu: ImuSeries, settings: PhysicsSettings = PhysicsSettings(), *,
               latency_s: Mapping[str, Any] | None = None) -> GyroClock:
    """The clock of ``imu`` (raw, device clock and frame) against ``reference`` (``q_refworld_refbody``):
    the rate magnitudes' cross-correlation, then a robust fit of offset and drift on the rate vectors
    alternated with a Wahba fit of the rotation and the gyro bias. The declared ``latency_s`` is taken
    out of the gyro's stamps first; a drift the recording cannot measure is held at 0 (flagged)."""
    s = settings
    flags: list[str] = []
    lat = parse_latency(latency_s) if latency_s is not None else parse_latency(0.0)
    if latency_s is None:
        flags.append("latency_not_declared: the sensors' own delay (low-pass group delay) is in the clock offset, not scored")
    fs = s.rate_hz
    tr, wr = body_rates(reference, reference.t_s[0], fs, s.smooth_s, s.max_interval_s)
    keep = ~_saturated(np.asarray(imu.gyr_rad_s), s.saturation_fraction)
    tg, wg = _gyro_rates(imu, np.asarray(lat["gyr"]), imu.t_s[0], fs, s, keep)
    rates = _Rates(tr, wr, np.gradient(wr, 1.0 / fs, axis=0), tg, wg)
    coarse = magnitude_offset(np.linalg.norm(wr, axis=1), np.linalg.norm(wg, axis=1), tr[0] - tg[0], fs, s.smooth_s,
                              s.min_overlap, (reference.source, imu.source), "the gyro and the reference")
    fit = _fit_gyro(rates, coarse.offset_s, s)
    # the clock's uncertainty from the offsets of windows; a drift the recording cannot measure is held at 0
    centres, offs = _window_offsets(rates, fit, s)
    window_drift = fit.drift_ppm  # the windows' offsets are at device time 0 with this drift held
    sigma_slope, sigma_mean = window_line_sigmas(centres, offs)
    drift_sigma = sigma_slope / (1.0 + fit.drift_ppm * 1e-6) * 1e6
    identifiable = drift_sigma <= s.drift_resolution_ppm
    if not identifiable:
        fit = _fit_gyro(rates, fit.offset_s, s, drift0=0.0)
        flags.append(drift_flag(drift_sigma, s.drift_resolution_ppm))
    u_mid = float(np.mean(fit.u))
    offset_sigma = math.sqrt(sigma_mean**2 + (u_mid * sigma_slope) ** 2) if identifiable else sigma_mean
    return GyroClock(fit.offset_s, fit.drift_ppm, offset_sigma, drift_sigma, bool(identifiable), coarse.peak, len(offs), lat, tuple(flags),
                     fit, rates, int((~keep).sum()), rate_mismatch(fit.w_ref, fit.w_dev, fit.weights, s),
                     windows=tuple((float(u), float(o + window_drift * 1e-6 * u)) for u, o in zip(centres, offs)), correlation=coarse)


@dataclass(frozen=True)
class Measurement:
    """What the raw sensors and the reference say, whatever estimator runs on the data.

    Attributes:
        clock: the gyro clock (:class:`GyroClock`).
        q_body: ``q_dev_refbody``.
        body_deg: its 1-sigma uncertainty, degrees.
        field_world_uT: the magnetic field in the reference world (None without a magnetometer).
        north_deg: 1-sigma of its heading, degrees (NaN without a magnetometer).
        up_world: the vertical in the reference world (its +z).
        single_axis: whether the motion turns about one axis.
        flags, diagnostics: as an :class:`Alignment`'s.
        runtime_s: how long it took.
        body_failure: why ``q_body`` is not identified by this recording (empty when it is): a
            score with it is not a score.
        field_failure: why the field (north, and so a magnetic ``q_world``) is not identified or
            not to be trusted (empty when it is); an estimator without north does not need it.
        field_spans_s: reference-time spans where the field is disturbed (:attr:`FieldCheck.spans_s`).
        body_definition_deg: how far another definition of the device frame may lie from the gyro's, degrees: the
            largest disagreement measured between the gyro's frame and another sensor's (the accelerometer's tilt
            at rest, ``gravity_to_vertical_deg``; the magnetometer's frame, ``gyro_to_mag_frame_deg``). An alignment
            that fits an estimator's attitudes (a dataset's, the fast method) defines ``q_body`` by what the filter
            sees, whose tilt is the accelerometer's (bench/results/body_definition.md measures it). NaN where
            neither is measured.
    """

    clock: GyroClock
    q_body: FloatArray
    body_deg: float
    field_world_uT: FloatArray | None
    north_deg: float
    up_world: FloatArray
    single_axis: bool
    flags: tuple[str, ...]
    diagnostics: Mapping[str, Any]
    runtime_s: float
    body_failure: tuple[str, ...] = ()
    field_failure: tuple[str, ...] = ()
    field_spans_s: tuple[tuple[float, float], ...] = ()
    body_definition_deg: float = float("nan")


def measure_physics(reference: AttitudeSeries, imu: ImuSeries, settings: PhysicsSettings = PhysicsSettings(), *,
                    latency_s: Mapping[str, Any] | None = None) -> Measurement:
    """The clock, ``q_body`` (``q_dev_refbody``) and the field in the reference world (``q_refworld_refbody``
    is the reference) from the raw data ``imu`` alone (see the module's description)."""
    start = time.perf_counter()
    s = settings
    clock = gyro_clock(reference, imu, s, latency_s=latency_s)
    fit, lat, flags = clock.fit, clock.latency_s, list(clock.flags)
    tr, wr = clock.rates.tr, clock.rates.wr

    # q_body: from the rates; about a single motion axis, from gravity at rest
    vals, vecs = np.linalg.eigh(fit.w_ref.T @ fit.w_ref)
    spread = float(np.sqrt(max(vals[1], 0.0) / max(vals[2], 1e-300)))
    axis_ref = vecs[:, 2]
    single_axis = spread < s.single_axis_spread
    rests = _rests(tr, wr, s)
    acc_dirs, up_ref = _gravity_at_rest(reference, imu, rests, fit.offset_s, fit.drift_ppm, lat["acc"])
    r_body = fit.r_body if single_axis else nearest_rotation(fit.m_gyro)  # gyro_frame of the clock's pairs
    if single_axis:
        if not len(acc_dirs):
            raise ImubenchError("a single-axis motion without a rest period: gravity cannot pin q_body about the motion axis "
                                "(record the rig at rest, or calibrate it on a free-rotation recording: --rig)", source=imu.source)
        r_body = _pin_about_axis(r_body, axis_ref, acc_dirs, up_ref)
        flags.append("single_axis: q_body about the motion axis from gravity at rest")
    elif not len(acc_dirs):
        flags.append("no_rest: no rest period to check gravity against the reference vertical")
    gravity_world = None
    if len(acc_dirs):
        # the accelerometer's gravity in the reference world, through the reference attitude and q_body
        up_dev = up_ref @ r_body.T
        gravity_err = np.degrees(np.arccos(np.clip(np.sum(up_dev * acc_dirs, axis=1), -1, 1)))
        gravity_world = float(np.sqrt(np.mean(gravity_err**2)))
        if gravity_world > 2.0:
            flags.append(f"gravity_off_vertical: the accelerometer at rest is {gravity_world:.1f} deg from the reference vertical "
                         "(a tilted reference world, or a wrong q_body)")
    noise_sigma = _jackknife_body(fit, s, axis_ref if single_axis else None)
    # and the sensors' misalignment: about a single axis, the gyro's axis (2 angles) and gravity about it
    body_sigma = math.sqrt(noise_sigma**2 + 3 * s.misalignment_prior_deg**2) if single_axis else noise_sigma

    # the field in the reference world, from the magnetometer
    diagnostics: dict[str, Any] = {}
    world_sigma = float("nan")
    m_world = None
    q_gyro = rot.from_matrix(r_body)
    q_body = q_gyro
    body_failure: list[str] = list(clock.failure)
    field_failure: list[str] = []
    field_spans: tuple[tuple[float, float], ...] = ()
    if imu.mag_uT is not None:
        t_mag, m_dev, r_ref_t, tau = _mag_pairs(reference, imu, fit.offset_s, fit.drift_ppm, lat["mag"], s)
        spread_field = _field_spread(m_dev)
        own = not single_axis and spread_field >= s.min_field_spread
        m_world, hard_iron, cov, b_mag, mag_res, eig = _field(m_dev, r_ref_t, r_body, s, own_frame=own)
        mag_res = float(np.sqrt(np.mean(np.sum(mag_res**2, axis=1))))
        horiz = math.hypot(m_world[0], m_world[1])
        heading_var = (m_world[1] ** 2 * cov[0, 0] + m_world[0] ** 2 * cov[1, 1] - 2 * m_world[0] * m_world[1] * cov[0, 1]) / horiz**4
        heading_jk = _jackknife_heading(t_mag, m_dev, r_ref_t, r_body, s, own_frame=own)
        if single_axis:  # no second sensor sees these directions: the misalignment is the stated prior
            # north: the magnetometer's frame about the vertical, and q_body's error carried into it
            world_sigma = math.sqrt(math.degrees(math.sqrt(max(heading_var, 0.0))) ** 2 + heading_jk**2 + s.misalignment_prior_deg**2)
        elif own:  # the magnetometer's frame checks the gyro's: a failure where they disagree, never averaged
            q_mag = rot.from_matrix(b_mag)
            mag_sigma = math.sqrt(_jackknife_mag_frame(t_mag, m_dev, r_ref_t, r_body, b_mag, s) ** 2 + 3 * s.misalignment_prior_deg**2 / 2)
            between = float(np.degrees(rot.angle_between(q_gyro, q_mag)))
            allowed = s.frame_agreement_sigmas * math.hypot(body_sigma, mag_sigma)
            diagnostics.update({"gyro_to_mag_frame_deg": between, "gyro_frame_deg": body_sigma, "mag_frame_deg": mag_sigma,
                                "gyro_to_mag_frame_allowed_deg": allowed})
            if between > allowed:
                field_failure.append(
                    f"frames_disagree: the gyro's and the magnetometer's frames differ by {between:.1f} deg (at most {allowed:.1f} "
                    "expected from their uncertainties): the magnetometer does not measure a fixed field in the rig's frames (a magnet "
                    "or iron near the path, a hard iron that moved); q_body is the gyro's, and north cannot be trusted")
            world_sigma = math.sqrt(math.degrees(math.sqrt(max(heading_var, 0.0))) ** 2 + heading_jk**2)
        else:  # the field seen from too few sides to fit the magnetometer's own frame
            world_sigma = math.sqrt(math.degrees(math.sqrt(max(heading_var, 0.0))) ** 2 + heading_jk**2 + s.misalignment_prior_deg**2)
        check = _field_check_of(m_dev, r_ref_t, tau, reference, rot.to_matrix(q_body), s)
        field_spans = check.spans_s
        field_failure += check.reasons(s)
        if not (world_sigma <= s.max_north_deg):
            field_failure.append(
                f"north_not_identified: north's 1-sigma is {world_sigma:.1f} deg (at most {s.max_north_deg:g}): the field is seen from "
                f"too few sides (spread {spread_field:.3f}) to tell it from the magnetometer's offset")
        diagnostics.update({
            "field_world_uT": m_world.tolist(),
            "field_heading_deg": math.degrees(math.atan2(m_world[1], m_world[0])),
            "field_dip_deg": math.degrees(math.atan2(-m_world[2], horiz)),
            "field_strength_uT": float(np.linalg.norm(m_world)),
            "field_direction_spread": spread_field,
            **check.as_dict(),
            "hard_iron_uT": hard_iron.tolist(),
            "hard_iron_prior_uT": s.hard_iron_prior_uT,
            "mag_residual_rms_uT": mag_res,
            "mag_frame_fitted": own,
        })
        if own:  # the magnetometer's own delay against the gyro: said, not applied (a field that varies along the path mimics it)
            delay_s, delay_sigma_s, delayed_north = _mag_delay(reference, imu, fit, lat["mag"], r_body, s)
            identified = delay_sigma_s <= s.max_mag_delay_sigma_s
            north_shift = (delayed_north - diagnostics["field_heading_deg"] + 180.0) % 360.0 - 180.0
            diagnostics.update({"mag_delay_s": delay_s if identified else None, "mag_delay_sigma_s": delay_sigma_s,
                                "north_shift_with_mag_delay_deg": north_shift if identified else None})
            if identified and abs(delay_s) > max(3.0 * delay_sigma_s, s.mag_delay_flag_s):
                flags.append(f"mag_delay: the magnetometer's samples lag the gyro's by {delay_s * 1e3:.1f} +- {delay_sigma_s * 1e3:.1f} ms "
                             f"beyond the declared latency; declared (latency_s.mag), north would move by {north_shift:+.2f} deg")
        if eig[0] < WEAK_INFORMATION:  # one direction of (field, offset) is not seen: the prior decided it
            flags.append("field_axis_unobservable: single-axis motion cannot tell the field along the motion axis from a "
                         "magnetometer offset along it (the prior decides); a rig calibration on a free-rotation recording fixes it")
        if field_failure:
            flags.append("magnetic_field_unusable: " + field_failure[0].split(":")[0] + (" (" + ", ".join(f.split(":")[0] for f in field_failure[1:]) + ")"
                                                                                        if len(field_failure) > 1 else ""))
    # how far another sensor puts the device frame from the gyro's (an alignment that fits a filter's attitudes lands there)
    spreads = [x for x in (gravity_world, diagnostics.get("gyro_to_mag_frame_deg")) if x is not None]
    body_definition = max(spreads) if spreads else float("nan")
    if not (body_sigma <= s.max_body_deg):
        body_failure.append(f"body_not_identified: q_body's 1-sigma is {body_sigma:.1f} deg (at most {s.max_body_deg:g}): the recording "
                            "turns too little about some axis to measure the sensor's frame")
    diagnostics.update({
        "observable": True,
        "axis_spread": spread,
        "rotation_excitation_rad_s": np.sqrt(np.maximum(vals, 0.0) / max(len(fit.w_ref), 1)).tolist(),  # RMS rate about each principal axis
        "motion_axis_refbody": axis_ref.tolist(),
        "single_axis": single_axis,
        **_clock_diagnostics(clock, latency_s is not None, s, reference),
        "gyro_bias_rad_s": fit.bias.tolist(),
        "gyro_residual_rms_rad_s": fit.residual_rad_s,
        "rests": len(acc_dirs),
        "gravity_to_vertical_deg": gravity_world,
        "body_from": "gyro+gravity" if single_axis else "gyro",
    })
    return Measurement(clock, q_body, body_sigma, m_world, world_sigma, np.array([0.0, 0.0, 1.0]), single_axis, tuple(flags),
                       diagnostics, time.perf_counter() - start, tuple(body_failure), tuple(field_failure), field_spans, body_definition)


def _clock_diagnostics(clock: GyroClock, declared: bool, settings: PhysicsSettings, reference: AttitudeSeries) -> dict[str, Any]:
    return {"reference_rate_spans_s": [list(sp) for sp in reference_rate_spans(clock, settings, reference.gap_t_s)],
            "drift_identifiable": clock.drift_identifiable, "peak_correlation": clock.peak_correlation, "clock_windows": clock.n_windows,
            "clock_window_offsets": [list(w) for w in clock.windows],
            "gyro_saturated_samples": clock.saturated, "latency_s": clock.latency_s, "latency_declared": declared}


def _world_for(device: AttitudeSeries, field_world: FloatArray | None, up_world: FloatArray, reference: AttitudeSeries,
               q_body: FloatArray, clock: GyroClock, settings: PhysicsSettings, source: str) -> tuple[FloatArray, str | None]:
    """``q_world`` in the convention of ``device.parent`` from the vertical and the field; for a frame
    without one (a 6D estimator), its heading fitted to the attitudes, and the flag that says so."""
    convention = earth.convention_of(device.parent)
    if convention is not None:
        if field_world is None:
            raise ImubenchError(f"the estimator's earth frame {device.parent!r} is magnetic ({convention}), but the raw data have "
                                "no magnetometer to find north with", source=source)
        return earth.q_world_earth_from(convention, field_world, up_world), None
    q_world = _heading_fit(reference, device, q_body, clock.offset_s, clock.drift_ppm, np.array([1.0, 0, 0, 0]), settings.max_interval_s)
    return q_world, (f"heading_fitted: the earth frame {device.parent!r} has no magnetic north, so its heading angle is "
                     "fitted to the attitudes (it absorbs the mean heading error); its tilt is from physics")


def _same_samples(device: AttitudeSeries, imu: ImuSeries) -> None:
    if len(imu.t_s) != len(device.t_s) or not np.allclose(imu.t_s, device.t_s, rtol=0, atol=1e-9):
        raise ImubenchError("the estimator output and its raw data must share their samples (same clock, same stamps)", source=device.source)


def _signed(q: FloatArray) -> FloatArray:
    return q if q[0] >= 0 else -q


def align_physics(
    reference: AttitudeSeries,
    device: AttitudeSeries,
    imu: ImuSeries,
    settings: PhysicsSettings = PhysicsSettings(),
    *,
    latency_s: Mapping[str, Any] | None = None,
) -> Alignment:
    """Clock, ``q_world`` and ``q_body`` of ``device`` (``q_devearth_dev``, an estimator's output on the
    raw data ``imu``: same clock, same sensor frame) against ``reference`` (``q_refworld_refbody``,
    z-up world), from ``imu`` and ``reference`` alone (see the module's description).

    ``latency_s`` is the device's declared sensor latency (:func:`~imubench.core.latency.parse_latency`);
    without it the gyro's delay goes into the clock offset, and the result says so. ``q_world`` is
    built in the earth convention that ``device.parent`` names (``*_enu``, ``*_ned``, ``*_nwu``); a frame
    without one (a 6D estimator) gets its heading fitted to the attitudes.
    """
    start = time.perf_counter()
    _same_samples(device, imu)
    m = measure_physics(reference, imu, settings, latency_s=latency_s)
    needs_north = earth.convention_of(device.parent) is not None
    if m.clock.failure:  # a gross error in the inputs: what builds on the rates says nothing more
        failure = m.clock.failure
    else:
        failure = m.body_failure + (m.field_failure if needs_north else ())
        if failure:  # what this recording does not identify: the rig's rotations do (imubench calibrate, then --rig)
            failure += (RIG_ADVICE,)
    q_world, flag = _world_for(device, m.field_world_uT, m.up_world, reference, m.q_body, m.clock, settings, imu.source)
    c = m.clock
    return Alignment(
        _signed(q_world), _signed(m.q_body), c.offset_s, c.drift_ppm, "physics",
        uncertainty={"offset_s": c.offset_sigma_s, "drift_ppm": c.drift_sigma_ppm, "world_deg": float("nan") if flag else m.north_deg,
                     "body_deg": m.body_deg, "body_definition_deg": m.body_definition_deg},
        diagnostics={**m.diagnostics, "earth_convention": earth.convention_of(device.parent) or ""},
        flags=m.flags + ((flag,) if flag else ()),
        runtime_s=time.perf_counter() - start,
        status="failed" if failure else "ok",
        failure=failure,
        curves=_curves(c),
    )


#: What a failed physics alignment tells the user to do.
RIG_ADVICE = ("fix: calibrate the rig on an undisturbed, rotation-rich recording of the same sensors (imubench calibrate REC "
              "--out rig.json), then score this one with --rig rig.json: the rotations come from the rig, only the clock from here")


def align_rig(
    reference: AttitudeSeries,
    device: AttitudeSeries,
    imu: ImuSeries,
    rig: Rig,
    name: str,
    settings: PhysicsSettings = PhysicsSettings(),
    *,
    latency_s: Mapping[str, Any] | None = None,
) -> Alignment:
    """``device``'s alignment with every rotation from ``rig`` (its device ``name``'s ``q_body``; ``q_world``
    from the rig's vertical and north in ``device.parent``'s convention) and only the clock from this
    recording: the raw gyro ``imu`` against ``reference``, the declared latency taken out."""
    start = time.perf_counter()
    _same_samples(device, imu)
    clock = gyro_clock(reference, imu, settings, latency_s=latency_s)
    d = rig.devices[name]
    q_world, flag = _world_for(device, rig.field_world_uT, rig.up_world, reference, d.q_body, clock, settings, imu.source)
    flags = clock.flags + ((flag,) if flag else ())
    diagnostics = {**_clock_diagnostics(clock, latency_s is not None, settings, reference), "observable": True, "rig": rig.recording,
                   "earth_convention": earth.convention_of(device.parent) or "", "body_from": f"rig ({d.method})"}
    if imu.mag_uT is not None:  # the rig's rotations need no field; a disturbed one is still said
        check = field_check(reference, imu, clock, rot.to_matrix(d.q_body), settings)
        diagnostics.update(check.as_dict())
        flags += tuple(f"{reason} (the estimator's magnetometer is disturbed; the rig's rotations are not)" for reason in check.reasons(settings))
    return Alignment(
        _signed(q_world), _signed(d.q_body), clock.offset_s, clock.drift_ppm, "rig",
        uncertainty={"offset_s": clock.offset_sigma_s, "drift_ppm": clock.drift_sigma_ppm, "world_deg": float("nan") if flag else rig.north_deg,
                     "body_deg": d.body_deg, "body_definition_deg": d.body_definition_deg},
        diagnostics=diagnostics,
        flags=flags,
        runtime_s=time.perf_counter() - start,
        status="failed" if clock.failure else "ok",
        failure=clock.failure,
        curves=_curves(clock),
    )


def _curves(clock: ClockFit) -> dict[str, Any]:
    """The alignment's curves (:attr:`Alignment.curves`): the gyro's and the reference's rate correlation."""
    return {"rate_correlation": clock.correlation.curve()} if clock.correlation is not None else {}


def field_check(reference: AttitudeSeries, imu: ImuSeries, clock: GyroClock, r_body: FloatArray,
                settings: PhysicsSettings = PhysicsSettings()) -> FieldCheck:
    """:func:`field_homogeneity` of ``imu``'s magnetometer against ``reference`` with ``q_body`` held (``r_body``,
    as a matrix) on ``clock``, the field and the offset fitted with it."""
    _, m_dev, r_ref_t, tau = _mag_pairs(reference, imu, clock.offset_s, clock.drift_ppm, float(clock.latency_s["mag"]), settings)
    return _field_check_of(m_dev, r_ref_t, tau, reference, r_body, settings)


def _field_check_of(m_dev: FloatArray, r_ref_t: FloatArray, tau: FloatArray, reference: AttitudeSeries, r_body: FloatArray,
                    settings: PhysicsSettings) -> FieldCheck:
    """:func:`field_homogeneity` of magnetometer pairs (:func:`_mag_pairs`) with ``B`` (``r_body``) held: the field
    and the offset fitted with it, the reference's positions at the pairs' times."""
    field_world, hard_iron = _field(m_dev, r_ref_t, r_body, settings, own_frame=False)[:2]
    return field_homogeneity(m_dev, r_ref_t, r_body, field_world, hard_iron, tau, _positions_at(reference, tau), settings)


def _jackknife_heading(t: FloatArray, m: FloatArray, r_ref_t: FloatArray, r_body: FloatArray, settings: PhysicsSettings,
                       *, own_frame: bool) -> float:
    """1-sigma (deg) of north's heading by a delete-one-window jackknife of the field fit."""
    win = window_index(t, settings.n_windows)
    stride = max(1, len(t) // 4000)  # the spread, not the estimate: fewer samples do
    headings = []
    for k in np.unique(win):
        keep = np.flatnonzero(win != k)[::stride]
        mw = _field(m[keep], r_ref_t[keep], r_body, settings, own_frame=own_frame)[0]
        headings.append(math.atan2(mw[1], mw[0]))
    h = np.unwrap(np.array(headings))
    return _jackknife_deg(h - h.mean())


def _jackknife_body(fit: _GyroFit, settings: PhysicsSettings, axis_ref: FloatArray | None = None) -> float:
    """1-sigma of ``B`` (deg) by a delete-one-window jackknife of the gyro's frame (:func:`gyro_frame`; NaN
    with under 3 windows). With ``axis_ref`` (single-axis motion, where the rates fix only where ``B`` puts that axis) the
    spread of the axis's direction."""
    win = window_index(fit.u, settings.n_windows)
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
            r = _wahba(fit.w_ref[keep], fit.w_dev[keep], fit.weights[keep])[0]
            angles.append(math.acos(min(1.0, abs(float((r @ axis_ref) @ (fit.r_body @ axis_ref))))))
    return _jackknife_deg(np.array(angles, dtype=float))


def _jackknife(deviations: FloatArray) -> float:
    """The delete-one jackknife's 1-sigma from the ``n`` leave-one-out estimates' deviations (in their unit):
    ``sqrt((n - 1) / n * sum d^2)``; NaN with under 3."""
    n = len(deviations)
    return math.sqrt((n - 1) / n * float(np.sum(np.square(deviations)))) if n >= 3 else float("nan")


def _jackknife_deg(deviations_rad: FloatArray) -> float:
    """:func:`_jackknife` of deviations in radians, in degrees."""
    return float(np.degrees(_jackknife(deviations_rad)))


def _fit(request: AlignRequest) -> Fit:
    """Physics on one device: its raw sensors against the reference, its declared latency taken out."""
    return Fit(align_physics(request.reference, request.device, request.raw, settings_of(request, PhysicsSettings),
                             latency_s=request.latency_s))


#: Physics in :data:`imubench.sync.methods.METHODS`.
METHOD = AlignMethod("physics", "clock and frames from the raw sensors, nothing from the estimator's output (docs/sync.md)",
                     _fit, fits_part=True, needs_raw=True, centred=True, settings_type=PhysicsSettings,
                     threads=True)
