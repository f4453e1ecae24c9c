"""The vertical: where gravity points in the reference world, measured by the accelerometer, and the rig's rests.

A mocap world's +z is up only as far as it was set level. Physics measures the vertical instead of assuming it
(:func:`measure_vertical`): the accelerometer, turned into the reference world through the reference attitude and
``q_body``, measures the specific force ``g up + a`` there, where ``a`` is the sensor's acceleration (the reference
body's, from its positions, and the lever arm's ``alpha x r + w x (w x r)``). In the world frame the model is linear:

    R B^T f = g up + a_ref + R A r + R b' + R E' v - d R B^T f'

with ``R`` the reference attitude, ``B`` q_body (the gyro's frame), ``A = [alpha]x + [w]x^2`` (the reference body
rate ``w`` and its derivative ``alpha``), and the nuisances: the accelerometer's bias ``b'`` and its linear distortion
``E'`` (misalignment, gains, non-orthogonality: 9 numbers) in the device frame, its lever arm ``r`` from the
reference body's origin, and its delay ``d``. The tilt (``up``'s two horizontal components) is a constant in the world
frame; the bias and distortion are constant in the device frame, so they turn with the rig: rotation tells them
apart. Without rotation (a translation, a rig that barely turns, rests all in one pose) a world tilt and an
accelerometer bias look the same: a tilt direction that no rotation separates from the nuisances (its information
below ``min_information``) is not fitted but held level, with the prior's 1-sigma (``world_tilt_prior_deg``).
Both sides are smoothed by the same Gaussian (the design column by column, so the smoothing is exact for a model
linear in its unknowns).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.filters import runs, smooth_known
from imubench.core.resample import positions_at, slerp_or_nan
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.physics.gyro import interp_columns
from imubench.sync.physics.settings import PhysicsSettings
from imubench.sync.physics.uncertainty import jackknife

FloatArray = NDArray[np.float64]

#: Standard gravity, m/s^2: the scale of the tilt's columns (the accelerometer's own gain is a nuisance).
GRAVITY_M_S2 = 9.80665
#: Unknowns of the vertical fit: the tilt (2), the bias (3), the distortion (9), the lever arm (3), the delay (1).
N_UNKNOWNS = 18
#: At most this many grid samples in the vertical fit, evenly strided.
MAX_VERTICAL_SAMPLES = 10000


def rests_of(tr: FloatArray, wr: FloatArray, settings: PhysicsSettings) -> list[tuple[float, float]]:
    """Reference-time intervals where the rig rests (smoothed rate below ``rest_rate_rad_s`` long enough)."""
    still = np.linalg.norm(wr, axis=1) < settings.rest_rate_rad_s  # NaN compares False: a gap is no rest
    out = []
    for a, b in runs(still):
        lo, hi = tr[a] + settings.rest_margin_s, tr[b - 1] - settings.rest_margin_s
        if hi - lo >= settings.rest_min_s - 2 * settings.rest_margin_s and hi > lo:
            out.append((float(lo), float(hi)))
    return out


def gravity_at_rest(reference: AttitudeSeries, imu: ImuSeries, rests, offset: float, drift: float, lat_acc: float,
                    world: FloatArray = np.array([0.0, 0.0, 1.0])):
    """Per rest: the accelerometer's mean direction (device frame) and the reference world's direction ``world`` (its +z
    unless given) in the L-frame."""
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
        up = (rot.to_matrix(rot.continuous(q)).transpose(0, 2, 1) @ world).mean(axis=0)  # R^T z: the world's +z in the L-frame
        acc_dirs.append(a / np.linalg.norm(a))
        up_ref.append(up / np.linalg.norm(up))
    return np.array(acc_dirs).reshape(-1, 3), np.array(up_ref).reshape(-1, 3)


@dataclass(frozen=True)
class Vertical:
    """The reference world's vertical as the accelerometer measures it (:func:`measure_vertical`).

    Attributes:
        up_world: the true up (against gravity) in reference-world coordinates, a unit vector.
        tilt_deg: the up's two horizontal components (about the world's -y and x: ``up ~ (tx, ty, 1)``), degrees.
        tilt_sigma_deg: their 1-sigma, degrees: the jackknife of the fit over ``n_windows`` stretches and a model error
            of the residual's size once per correlation time of the residual (:func:`independent_looks`), or the prior's
            for a component not identified.
        information: the per-sample information of the tilt's two principal directions (0 to 1; below
            ``min_information`` the direction is held level).
        identified: how many of the two tilt directions the recording identifies (0, 1, 2).
        source: ``"motion"`` (every sample; the reference's positions give its accelerations), ``"rests"`` (no
            positions: the samples at rest) or ``"none"`` (too few samples: level assumed).
        acc_frame_deg: the rotation part of the accelerometer's distortion against the device frame, degrees.
        lever_arm_m: the sensor's position from the reference body's origin, reference body frame, metres.
        residual_m_s2: RMS residual of the fit.
        samples: grid samples fitted.
    """

    up_world: FloatArray
    tilt_deg: tuple[float, float]
    tilt_sigma_deg: tuple[float, float]
    information: tuple[float, float]
    identified: int
    source: str
    acc_frame_deg: float = float("nan")
    lever_arm_m: tuple[float, float, float] | None = None
    residual_m_s2: float = float("nan")
    samples: int = 0

    @property
    def tilt_total_deg(self) -> float:
        """The angle between the measured up and the reference world's +z, degrees."""
        return float(np.degrees(math.acos(min(1.0, abs(float(self.up_world[2]))))))

    def as_dict(self) -> dict[str, object]:
        return {"up_world": self.up_world.tolist(), "tilt_deg": list(self.tilt_deg), "tilt_sigma_deg": list(self.tilt_sigma_deg),
                "tilt_total_deg": self.tilt_total_deg, "information": list(self.information), "identified": self.identified,
                "source": self.source, "acc_frame_deg": self.acc_frame_deg,
                "lever_arm_m": list(self.lever_arm_m) if self.lever_arm_m is not None else None,
                "residual_m_s2": self.residual_m_s2, "samples": self.samples}


def level(settings: PhysicsSettings, source: str = "none") -> Vertical:
    """The vertical assumed level, with the prior's 1-sigma."""
    prior = settings.world_tilt_prior_deg
    return Vertical(np.array([0.0, 0.0, 1.0]), (0.0, 0.0), (prior, prior), (0.0, 0.0), 0, source)


def _skew(v: FloatArray) -> FloatArray:
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


@dataclass(frozen=True)
class _Design:
    """The vertical fit's linear problem: ``target = design @ x`` per sample, world frame, m/s^2; ``window`` of each sample."""

    design: FloatArray  # (n, 3, N_UNKNOWNS)
    target: FloatArray  # (n, 3)
    window: NDArray[np.intp]
    source: str


def _body_rate(imu: ImuSeries, t_dev: FloatArray, lat_gyr: FloatArray, r_body: FloatArray, bias: FloatArray, fs: float) -> tuple[FloatArray, FloatArray]:
    """The gyro's rate in the L-frame (``B^T (w - bias)``, rad/s) at the device times ``t_dev`` (each axis's declared latency
    taken out), and its derivative (rad/s^2): unsmoothed, so that the lever arm's columns are smoothed once, as the
    accelerometer is (a rate smoothed before it is squared would be smoothed twice, and the lever arm fitted 5 % long)."""
    w = np.column_stack([np.interp(t_dev + lat_gyr[k], imu.t_s, imu.gyr_rad_s[:, k], left=np.nan, right=np.nan) for k in range(3)])
    w = (w - bias) @ r_body  # row-wise B^T (w - b)
    return w, np.gradient(w, 1.0 / fs, axis=0)


@dataclass(frozen=True)
class _Parts:
    """What the vertical fit's design is built from, computed once for both of its passes (:func:`_parts`): only the
    distortion's columns change when the first pass's lever arm is put in (:func:`_design`)."""

    known: NDArray[np.bool_]
    r_world: FloatArray  # (n, 3, 3) L-frame -> world
    spec: FloatArray  # (n, 3) world-frame specific force, +z up
    lever: FloatArray  # (n, 3, 3): the lever arm's acceleration is lever @ r (L-frame)
    columns: tuple[FloatArray, FloatArray, FloatArray]  # the smoothed bias, lever-arm and delay columns
    measured: FloatArray
    acc_ref_known: NDArray[np.bool_]
    source: str


def _parts(reference: AttitudeSeries, imu: ImuSeries, tr: FloatArray, wr: FloatArray, offset_s: float, drift_ppm: float, r_body: FloatArray,
           bias: FloatArray, lat_acc: float, lat_gyr: FloatArray, settings: PhysicsSettings) -> _Parts | None:
    """The vertical fit's samples on the reference grid ``tr`` (its smoothed body rates ``wr``, L-frame, tell the rests):
    everything of its design but the distortion's columns; None with too few samples."""
    fs = settings.rate_hz
    sigma = settings.smooth_s * fs
    t_dev = (tr - offset_s) / (1.0 + drift_ppm * 1e-6) + lat_acc
    f = interp_columns(imu.t_s, imu.acc_m_s2, t_dev)
    omega, alpha = _body_rate(imu, t_dev - lat_acc, lat_gyr, r_body, bias, fs)
    q = slerp_or_nan(reference, tr, settings.max_interval_s)
    known = np.isfinite(f).all(axis=1) & np.isfinite(q).all(axis=1) & np.isfinite(wr).all(axis=1) & np.isfinite(alpha).all(axis=1)
    f0 = np.where(known[:, None], f, 0.0)
    r_world = rot.to_matrix(np.where(known[:, None], q, [1.0, 0.0, 0.0, 0.0]))  # L-frame -> world
    p = positions_at(reference, tr)
    if p is not None:
        known &= np.isfinite(p).all(axis=1)
        p_s = smooth_known(p, known, sigma)
        acc_ref = np.gradient(np.gradient(p_s, 1.0 / fs, axis=0), 1.0 / fs, axis=0)  # the reference body origin's, world frame
        source = "motion"
    else:  # without positions the reference body's acceleration is unknown: only its rests
        acc_ref = np.zeros((len(tr), 3))
        known &= np.linalg.norm(np.where(np.isfinite(wr), wr, np.inf), axis=1) < settings.rest_rate_rad_s
        source = "rests"
    if known.sum() < 50:
        return None
    spec = GRAVITY_M_S2 * np.array([0.0, 0.0, 1.0]) + np.where(np.isfinite(acc_ref), acc_ref, 0.0)  # world-frame specific force, +z up
    omega, alpha = (np.where(known[:, None], v, 0.0) for v in (omega, alpha))
    lever = _skew(alpha) + _skew(omega) @ _skew(omega)  # the lever arm's acceleration is lever @ r (L-frame)
    to_world = r_world @ r_body.T  # device -> world
    columns = (
        smooth_known(r_world, known, sigma),  # the bias b' (device frame, through B^T: its columns are R's)
        smooth_known(r_world @ lever, known, sigma),  # the lever arm
        -smooth_known(np.einsum("nij,nj->ni", to_world, np.gradient(f0, 1.0 / fs, axis=0)), known, sigma)[:, :, None],  # the delay
    )
    measured = smooth_known(np.einsum("nij,nj->ni", to_world, f0), known, sigma)
    return _Parts(known, r_world, spec, lever, columns, measured, np.isfinite(acc_ref).all(axis=1), source)


def _design(parts: _Parts, settings: PhysicsSettings, lever_m: FloatArray | None = None) -> _Design | None:
    """The vertical fit's linear problem from its :func:`_parts`, or None with too few samples. With ``lever_m`` (a first
    fit's lever arm) the distortion's columns hold the lever arm's acceleration too."""
    known, r_world, spec = parts.known, parts.r_world, parts.spec
    spec_body = np.einsum("nji,nj->ni", r_world, spec) + (parts.lever @ lever_m if lever_m is not None else 0.0)
    bias_cols, lever_cols, delay_cols = parts.columns
    distortion = smooth_known(r_world[:, :, :, None] * spec_body[:, None, None, :], known, settings.smooth_s * settings.rate_hz)
    distortion = distortion.reshape(-1, 3, 9)  # E' v
    design = np.concatenate([np.broadcast_to(GRAVITY_M_S2 * np.eye(3)[:, :2], (len(known), 3, 2)), bias_cols, distortion, lever_cols,
                             delay_cols], axis=2)
    if parts.source == "rests":  # at rest the accelerometer sees one vector per pose: its frame's rotation and its bias only
        e = design[:, :, 5:14].copy()
        design[:, :, 5:14] = 0.0
        for c, (plus, minus) in enumerate(((7, 5), (2, 6), (3, 1))):  # [c]x: the antisymmetric part of E', entries (j, k) at 3 j + k
            design[:, :, 5 + c] = e[:, :, plus] - e[:, :, minus]
        design[:, :, 14:] = 0.0
    measured = parts.measured
    ok = np.isfinite(measured).all(axis=1) & np.isfinite(design).all(axis=(1, 2)) & parts.acc_ref_known
    idx = np.flatnonzero(ok)
    idx = idx[:: max(1, int(np.ceil(len(idx) / MAX_VERTICAL_SAMPLES)))]
    if len(idx) < 50:
        return None
    window = np.minimum((np.arange(len(idx)) * settings.n_windows) // len(idx), settings.n_windows - 1)
    return _Design(design[idx], measured[idx] - spec[idx], window, parts.source)


def _normal(design: FloatArray, target: FloatArray, weights: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The weighted normal matrix and right-hand side of ``target = design @ x`` (samples of 3 rows each)."""
    root = np.sqrt(weights)[:, None, None]
    flat = (design * root).reshape(-1, design.shape[2])
    return flat.T @ flat, flat.T @ (target * root[:, :, 0]).reshape(-1)


def _solve_normal(normal: FloatArray, rhs: FloatArray, count: float, floor: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The unknowns from the normal equations, the tilt's information per principal direction (per unit weight) and the
    directions (columns): a tilt direction below ``floor`` is held level (the nuisances take what it would have)."""
    cross = normal[:2, 2:]
    schur = normal[:2, :2] - cross @ np.linalg.pinv(normal[2:, 2:], rcond=1e-10) @ cross.T
    info, directions = np.linalg.eigh(schur / (count * GRAVITY_M_S2**2))
    basis = directions[:, info >= floor]
    reduce = np.zeros((N_UNKNOWNS, N_UNKNOWNS - 2 + basis.shape[1]))
    reduce[:2, : basis.shape[1]] = basis
    reduce[2:, basis.shape[1]:] = np.eye(N_UNKNOWNS - 2)
    return reduce @ np.linalg.lstsq(reduce.T @ normal @ reduce, reduce.T @ rhs, rcond=1e-12)[0], info, directions


def _solve(d: _Design, floor: float, iterations: int = 4) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The fit (robust soft-L1 weights): the unknowns, the tilt's information per principal direction and the
    directions (columns), the residuals' norms and the final weights."""
    weights = np.ones(len(d.target))
    for _ in range(iterations):
        x, info, directions = _solve_normal(*_normal(d.design, d.target, weights), float(weights.sum()), floor)
        norms = np.linalg.norm(d.target - d.design @ x, axis=1)
        scale = max(float(np.median(norms)), 1e-9)
        weights = 1.0 / np.sqrt(1.0 + (norms / scale) ** 2)
    return x, info, directions, norms, weights


def measure_vertical(reference: AttitudeSeries, imu: ImuSeries, tr: FloatArray, wr: FloatArray, offset_s: float, drift_ppm: float,
                     r_body: FloatArray, bias: FloatArray, lat_acc: float, lat_gyr: FloatArray,
                     settings: PhysicsSettings = PhysicsSettings()) -> Vertical:
    """The reference world's up from the accelerometer of ``imu`` (device frame and clock) against ``reference``
    (``q_refworld_refbody``) on the clock ``offset_s``, ``drift_ppm`` with ``q_body`` ``r_body`` (as a matrix), on the
    reference grid ``tr`` (seconds) with its smoothed body rates ``wr`` (rad/s, L-frame: the gyro clock's); the lever
    arm's acceleration from the gyro (its ``bias``, rad/s, device frame; ``lat_acc`` and ``lat_gyr`` the declared
    latencies, seconds): see the module's description. Level, with the prior's 1-sigma, where the recording cannot tell."""
    args = (reference, imu, tr, wr, offset_s, drift_ppm, r_body, bias, lat_acc, np.asarray(lat_gyr, dtype=float), settings)
    parts = _parts(*args)
    d = _design(parts, settings) if parts is not None else None
    if d is None:
        return level(settings)
    floor, prior = settings.min_information, math.radians(settings.world_tilt_prior_deg)
    x = _solve(d, floor)[0]
    d = _design(parts, settings, lever_m=x[14:17])  # the distortion acts on the lever arm's acceleration too
    x, info, directions, norms, weights = _solve(d, floor)
    seen = info >= floor
    # the tilt's 1-sigma along each principal direction: where seen, the jackknife over the windows and a model error of the
    # residual's size, once per correlation time of the residual (its information per sample known); elsewhere the prior's
    normal, rhs = _normal(d.design, d.target, weights)
    leave_out = []
    for k in range(settings.n_windows):  # each window's normal equations taken out of the whole's (the whole's weights)
        inside = d.window == k
        if inside.any():
            n_k, r_k = _normal(d.design[inside], d.target[inside], weights[inside])
            leave_out.append(_solve_normal(normal - n_k, rhs - r_k, float(weights.sum() - weights[inside].sum()), floor)[0][:2])
    leave_out = np.array(leave_out)
    along = leave_out @ directions
    residual = float(np.sqrt(np.mean(norms**2)))
    model = residual / GRAVITY_M_S2 / np.sqrt(np.maximum(info, 1e-12) * independent_looks(norms, settings.n_windows))
    sigma_dir = np.where(seen, np.sqrt(np.array([jackknife(a - a.mean()) for a in along.T]) ** 2 + model**2), prior)
    sigma_xy = np.sqrt((directions**2) @ sigma_dir**2)  # back onto the world's axes (the directions are orthonormal)
    up = np.array([x[0], x[1], 1.0])
    distortion = x[5:14].reshape(3, 3)
    rotation = x[5:8] if d.source == "rests" else \
        0.5 * np.array([distortion[2, 1] - distortion[1, 2], distortion[0, 2] - distortion[2, 0], distortion[1, 0] - distortion[0, 1]])
    return Vertical(up / np.linalg.norm(up), tuple(float(v) for v in np.degrees(x[:2])), tuple(float(v) for v in np.degrees(sigma_xy)),
                    tuple(float(v) for v in info), int(seen.sum()), d.source, float(np.degrees(np.linalg.norm(rotation))),
                    tuple(float(v) for v in x[14:17]), residual, len(d.target))


def independent_looks(residual: FloatArray, at_least: int) -> float:
    """How many independent looks a series of residuals (in time order) holds: its length over its integrated
    autocorrelation time (``1 + 2 sum rho_k``, summed until ``rho_k`` first falls below 0.05), at least ``at_least``."""
    n = len(residual)
    x = np.asarray(residual, dtype=float) - float(np.mean(residual))
    spectrum = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    if not acf[0] > 0:
        return float(n)
    rho = acf / acf[0]
    below = np.flatnonzero(rho[1:] < 0.05)
    last = int(below[0]) if len(below) else n - 1
    tau = 1.0 + 2.0 * float(np.sum(rho[1 : last + 1]))
    return float(min(n, max(at_least, n / max(tau, 1.0))))


def tilt_of(up_world: FloatArray, delta_rad: FloatArray) -> FloatArray:
    """``up_world`` moved by ``delta_rad`` (its horizontal components' change, radians), a unit vector again."""
    up = np.asarray(up_world, dtype=float) / up_world[2] + np.array([delta_rad[0], delta_rad[1], 0.0])
    return up / np.linalg.norm(up)
