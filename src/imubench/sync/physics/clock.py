"""The device clock from its raw gyro: the rate magnitudes' cross-correlation, then a robust fit of offset and drift on the
rate vectors alternated with the gyro's linear model; its uncertainty from windows; the reference's spans that the
gyro does not see (gap-filled mocap)."""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.core.filters import gaussian_smooth, spans
from imubench.core.latency import SensorLatency, parse_latency
from imubench.core.rates import body_rates
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.core.wahba import linear_map
from imubench.sync.clock import ClockFit, bartlett_hac, drift_flag, magnitude_offset
from imubench.sync.physics.gyro import PairedRates, gyro_rates, interp_columns, rate_mismatch, saturated_samples, wahba
from imubench.sync.physics.settings import PhysicsSettings

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class GyroFit:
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


def fit_gyro(r: PairedRates, offset0: float, settings: PhysicsSettings, drift0: float | None = None) -> GyroFit:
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
        w = interp_columns(r.tr, r.wr, tau)
        ok = np.isfinite(w).all(axis=1)
        if ok.sum() < 10:
            raise ImubenchError("fewer than 10 gyro samples overlap the reference once synchronised")
        m_gyro, m_bias = linear_map(w[ok], g[ok], weights[ok])
        for _ in range(3):  # Gauss-Newton on (offset, drift) with the gyro's model held; robust (soft-L1) weights
            tau = offset + (1.0 + drift * 1e-6) * u
            w, dw = interp_columns(r.tr, r.wr, tau), interp_columns(r.tr, r.dwr, tau)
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
    w = interp_columns(r.tr, r.wr, tau)
    ok = np.isfinite(w).all(axis=1)
    r_body, bias = wahba(w[ok], g[ok], weights[ok])
    m_gyro, m_bias = linear_map(w[ok], g[ok], weights[ok])
    res = np.linalg.norm(g[ok] - bias - w[ok] @ r_body.T, axis=1)
    return GyroFit(float(offset), float(drift), r_body, bias, m_gyro, m_bias, u[ok], w[ok], g[ok], weights[ok],
                    float(np.sqrt(np.mean(res**2))))


def clock_sigmas(r: PairedRates, fit: GyroFit, settings: PhysicsSettings, *, drift_held: bool = False) -> tuple[float, float]:
    """1-sigma of the clock offset at device time 0 (seconds) and of the drift (ppm; NaN where ``drift_held``) from the
    joint least squares of :func:`fit_gyro`: offset, drift and the gyro's linear model (9 numbers and a bias) estimated
    together, so what the model leaves uncertain is in the clock's, and the residuals' correlation in time counted (a
    Newey-West sandwich, :func:`~imubench.sync.clock.bartlett_hac`, over ``clock_correlation_s``). A line through
    windows' offsets with the model held sees only what differs between windows: on the virtual lab's trial B its
    offset 1-sigma covered the error within 2 on 73 % of the runs."""
    tau = fit.offset_s + (1.0 + fit.drift_ppm * 1e-6) * fit.u
    w, dw = interp_columns(r.tr, r.wr, tau), interp_columns(r.tr, r.dwr, tau)
    ok = np.isfinite(w).all(axis=1) & np.isfinite(dw).all(axis=1)
    if ok.sum() < 20:
        return float("inf"), float("inf")
    u, w, dw, wts = fit.u[ok], w[ok], dw[ok], fit.weights[ok]
    res = fit.w_dev[ok] - fit.m_bias - w @ fit.m_gyro.T
    jac = dw @ fit.m_gyro.T  # d(model)/d(offset)
    u_mid = float(np.mean(u))
    n = len(u)
    clock = [jac] if drift_held else [jac, jac * ((u - u_mid) * 1e-6)[:, None]]  # the offset (at the middle, with a drift) and the drift, ppm
    model = np.zeros((n, 3, 12))  # d(model)/d(m_gyro[i, j]) = w_j e_i, d/d(m_bias[i]) = e_i
    for i in range(3):
        model[:, i, 3 * i : 3 * i + 3] = w
        model[:, i, 9 + i] = 1.0
    cols = np.concatenate([np.stack(clock, axis=-1), model], axis=-1)
    hess = np.einsum("n,nip,niq->pq", wts, cols, cols)
    scores = np.einsum("n,nip,ni->np", wts, cols, res)
    # inverted with each parameter scaled to unit information, directions the motion leaves unexcited (a single axis: the
    # model's columns for the others) dropped, as linear_map's minimum-norm fit does: not a near-singular matrix's noise
    diag = np.diag(hess).copy()
    if not diag[0] > 0:
        return float("inf"), float("inf")
    gyro_model = slice(len(clock), len(clock) + 9)  # a column of the gyro's model 1e-12 of the best excited one's information is round-off
    diag[gyro_model] = np.where(diag[gyro_model] > 1e-12 * diag[gyro_model].max(), diag[gyro_model], 0.0)
    scale = np.where(diag > 0, 1.0 / np.sqrt(np.where(diag > 0, diag, 1.0)), 0.0)
    h_inv = scale[:, None] * np.linalg.pinv(scale[:, None] * hess * scale[None, :], rcond=1e-10, hermitian=True) * scale[None, :]
    # what is reported: the offset at device time 0 (the middle's, less the drift over the middle) and the drift
    rows = np.zeros((1 if drift_held else 2, cols.shape[-1]))
    rows[0, 0] = 1.0
    if not drift_held:
        rows[0, 1] = -u_mid * 1e-6
        rows[1, 1] = 1.0
    lags = round(settings.clock_correlation_s / max(float(np.median(np.diff(u))), 1e-9))
    cov = bartlett_hac(scores @ (rows @ h_inv).T, lags)
    sig = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return float(sig[0]), (float("nan") if drift_held else float(sig[1]))


def window_offsets(r: PairedRates, fit: GyroFit, settings: PhysicsSettings) -> tuple[FloatArray, FloatArray]:
    """Per window of the recording: its centre (device time) and the offset that fits it best, with
    the rotations and drift held (what the figures draw; the clock's uncertainty is :func:`clock_sigmas`')."""
    edges = np.linspace(fit.u[0], fit.u[-1], settings.n_windows + 1)
    centres, offsets = [], []
    for lo, hi in itertools.pairwise(edges):
        sel = (fit.u >= lo) & (fit.u < hi)
        if sel.sum() < 20:
            continue
        u, wts = fit.u[sel], fit.weights[sel]
        g = interp_columns(r.tg, r.wg, u)
        off = fit.offset_s
        for _ in range(3):
            tau = off + (1.0 + fit.drift_ppm * 1e-6) * u
            w, dw = interp_columns(r.tr, r.wr, tau), interp_columns(r.tr, r.dwr, tau)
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


@dataclass(frozen=True)
class GyroClock(ClockFit):
    """The device clock from its raw gyro against the reference body rate (a :class:`ClockFit`), with the
    declared latency that was taken out, the flags, and the fit itself (rates, Wahba rotation, gyro
    bias) for what builds on it."""

    latency_s: SensorLatency
    flags: tuple[str, ...]
    fit: GyroFit
    rates: PairedRates
    saturated: int
    failure: tuple[str, ...] = ()


def gyro_clock(reference: AttitudeSeries, imu: ImuSeries, settings: PhysicsSettings = PhysicsSettings(), *,
               latency_s: SensorLatency | Mapping[str, Any] | float | None = None) -> GyroClock:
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
    keep = ~saturated_samples(np.asarray(imu.gyr_rad_s), s.saturation_fraction)
    tg, wg = gyro_rates(imu, np.asarray(lat.gyr_s), imu.t_s[0], fs, s, keep)
    rates = PairedRates(tr, wr, np.gradient(wr, 1.0 / fs, axis=0), tg, wg)
    coarse = magnitude_offset(np.linalg.norm(wr, axis=1), np.linalg.norm(wg, axis=1), tr[0] - tg[0], fs, s.smooth_s,
                              s.min_overlap, (reference.source, imu.source), "the gyro and the reference")
    fit = fit_gyro(rates, coarse.offset_s, s)
    # the clock's uncertainty from the joint fit; a drift the recording cannot measure is held at 0
    centres, offs = window_offsets(rates, fit, s)  # each window's own offset: what the figures draw
    window_drift = fit.drift_ppm  # the windows' offsets are at device time 0 with this drift held
    offset_sigma, drift_sigma = clock_sigmas(rates, fit, s)
    identifiable = drift_sigma <= s.drift_resolution_ppm
    if not identifiable:
        fit = fit_gyro(rates, fit.offset_s, s, drift0=0.0)
        flags.append(drift_flag(drift_sigma, s.drift_resolution_ppm))
        offset_sigma = clock_sigmas(rates, fit, s, drift_held=True)[0]
    return GyroClock(fit.offset_s, fit.drift_ppm, offset_sigma, drift_sigma, bool(identifiable), coarse.peak, len(offs), lat, tuple(flags),
                     fit, rates, int((~keep).sum()), rate_mismatch(fit.w_ref, fit.w_dev, fit.weights, s),
                     windows=tuple((float(u), float(o + window_drift * 1e-6 * u)) for u, o in zip(centres, offs)), correlation=coarse)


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
    return spans(t_ref, bad, settings.rate_span_smooth_s, join_s=3 * settings.rate_span_smooth_s)  # a fill's rate may cross the gyro's


def clock_diagnostics(clock: GyroClock, declared: bool, settings: PhysicsSettings, reference: AttitudeSeries) -> dict[str, Any]:
    return {"reference_rate_spans_s": [list(sp) for sp in reference_rate_spans(clock, settings, reference.gap_t_s)],
            "drift_identifiable": clock.drift_identifiable, "peak_correlation": clock.peak_correlation, "clock_windows": clock.n_windows,
            "clock_window_offsets": [list(w) for w in clock.windows],
            "gyro_saturated_samples": clock.saturated, "latency_s": clock.latency_s.as_dict(), "latency_declared": declared}


def curves(clock: ClockFit) -> dict[str, Any]:
    """The alignment's curves (:attr:`Alignment.curves`): the gyro's and the reference's rate correlation."""
    return {"rate_correlation": clock.correlation.curve()} if clock.correlation is not None else {}
