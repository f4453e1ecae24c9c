"""The magnetic field and the magnetometer's offset (hard iron), frame and delay, from the magnetometer against the
reference: the field in the reference world, and the jackknife of its heading and of the magnetometer's frame."""

from __future__ import annotations

import functools
import math
import operator
from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.resample import slerp_or_nan
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.core.wahba import nearest_rotation
from imubench.sync.clock import window_index
from imubench.sync.physics.clock import GyroFit
from imubench.sync.physics.settings import PhysicsSettings
from imubench.sync.physics.uncertainty import jackknife, jackknife_deg

FloatArray = NDArray[np.float64]


def mag_pairs(reference: AttitudeSeries, imu: ImuSeries, offset: float, drift: float, lat_mag: float, settings: PhysicsSettings):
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


def heading_deg(field_world: FloatArray, up_world: FloatArray = np.array([0.0, 0.0, 1.0])) -> float:
    """The heading of the field's part perpendicular to ``up_world`` (reference world), degrees from the world's +x
    towards +y, both turned by the smallest rotation that takes ``up_world`` to +z (level: the field's own heading)."""
    up = np.asarray(up_world, dtype=float) / np.linalg.norm(up_world)
    turned = rot.rotate(rot.from_rotvec(rot.rotvec_between(up, [0.0, 0.0, 1.0])), field_world)
    return math.degrees(math.atan2(float(turned[1]), float(turned[0])))


def field_spread(m_dev: FloatArray) -> float:
    """How many sides the magnetometer saw the field from: the smallest eigenvalue of the scatter of its
    unit directions (device frame); 0 for a device that never turns, 1/3 for every direction alike."""
    norm = np.linalg.norm(m_dev, axis=1)
    d = m_dev / np.maximum(norm, 1e-9)[:, None]
    return float(np.linalg.eigvalsh(np.cov(d.T))[0]) if len(d) > 3 else 0.0


@dataclass(frozen=True)
class FieldMoments:
    """The sums over magnetometer samples that the field fits need (:func:`field_moments`): their count; the held
    frame's normal matrix and right-hand side of ``m = [B R^T, I] (m_world, h)`` and the sum of ``|m|^2``; the own
    frame's moments of ``R^T`` and ``m``. Moments add: a jackknife's leave-one-out moments are the whole's less a window's."""

    n: float
    normal: FloatArray  # (6, 6)
    rhs: FloatArray  # (6,)
    mm: float
    second: FloatArray  # (3, 3, 3, 3): sum of R^T_ab R^T_cd
    cross: FloatArray  # (3, 3, 3): sum of R^T_ab m_c
    r_sum: FloatArray  # (3, 3)
    m_sum: FloatArray  # (3,)

    def __add__(self, other: FieldMoments) -> FieldMoments:
        return FieldMoments(*(getattr(self, f.name) + getattr(other, f.name) for f in fields(self)))

    def __sub__(self, other: FieldMoments) -> FieldMoments:
        return FieldMoments(*(getattr(self, f.name) - getattr(other, f.name) for f in fields(self)))


def field_moments(m: FloatArray, r_ref_t: FloatArray, r_body: FloatArray) -> FieldMoments:
    """:class:`FieldMoments` of magnetometer samples ``m`` (N, 3, uT, device frame) with the reference's world -> L-frame
    matrices ``r_ref_t`` (N, 3, 3) at their times, ``B`` held at ``r_body`` for the held frame's."""
    n = len(m)
    design = np.concatenate([r_body @ r_ref_t, np.broadcast_to(np.eye(3), (n, 3, 3))], axis=2).reshape(3 * n, 6)  # m_dev = A m_world + h
    flat = r_ref_t.reshape(n, 9)
    return FieldMoments(float(n), design.T @ design, design.T @ m.reshape(-1), float(np.sum(m * m)), (flat.T @ flat).reshape(3, 3, 3, 3),
                        (flat.T @ m).reshape(3, 3, 3), r_ref_t.sum(axis=0), m.sum(axis=0))


def solve_field(mo: FieldMoments, settings: PhysicsSettings, *, own_frame: bool, start: FloatArray | None = None):
    """The field fit of :func:`fit_field` from its moments: the field, the offset, their covariance, the magnetometer's
    matrix ``M`` (None for the held frame), the held frame's normal matrix's eigenvalues per sample. ``start``: the own
    frame's starting field (default: the held frame's solution)."""
    n = mo.n
    eig, vec = np.linalg.eigh(mo.normal)
    seen = eig > settings.min_information * n  # a direction seen more weakly is the prior's
    normal_seen = (vec * (eig * seen)) @ vec.T
    rhs_seen = vec @ ((vec.T @ mo.rhs) * seen)
    sigma2 = 1.0
    for _ in range(2):  # the prior's weight is the noise variance over the prior variance
        prior = np.zeros((6, 6))
        prior[3:, 3:] = np.eye(3) * sigma2 / settings.hard_iron_prior_uT**2
        x = np.linalg.solve(normal_seen + prior, rhs_seen)
        squares = mo.mm - 2.0 * float(x @ mo.rhs) + float(x @ mo.normal @ x)  # sum |m - D x|^2
        sigma2 = max(squares / max(3 * n - 6, 1), 1e-12)
    cov = sigma2 * np.linalg.inv(normal_seen + prior)
    if not own_frame:
        return x[:3], x[3:], cov, None, eig / n
    m_world, mat, hard_iron = _own_frame(mo, x[:3] if start is None else start)
    return m_world, hard_iron, cov, mat, eig / n


def fit_field(m: FloatArray, r_ref_t: FloatArray, r_body: FloatArray, settings: PhysicsSettings, *, own_frame: bool):
    """The field in the reference world and the hard-iron offset (device frame), microtesla.

    ``m`` are magnetometer samples (N, 3) and ``r_ref_t`` the reference's world -> L-frame matrices
    at their times (N, 3, 3).

    * ``own_frame`` (rotation-rich motion, where the magnetometer sees the field from every side):
      the linear model ``m_dev = M R_ref^T m_world + h`` with ``M`` a general matrix (the
      magnetometer's frame, gains and axis misalignment; its nearest rotation is the
      magnetometer's ``B``), fitted alternately with ``m_world`` (scale fixed by ``det M = 1``), so
      that the magnetometer's misalignment cannot bias north.
    * otherwise ``B`` is held (``r_body``) and ``m_dev = B R_ref^T m_world + h`` is linear, solved
      with a Gaussian prior on ``h``; directions the data barely see (their information per sample
      below ``min_information``: a single-axis motion's field along the axis against the offset along
      it, a translation's every direction) are left to the prior.

    Returns the field, the offset, the covariance of (field, offset) (noise and prior; not the
    jackknife), the magnetometer's ``B`` (as a matrix), the residuals (N, 3) and the normal matrix's
    eigenvalues per sample.
    """
    m_world, hard_iron, cov, mat, eig = solve_field(field_moments(m, r_ref_t, r_body), settings, own_frame=own_frame)
    if mat is None:
        return m_world, hard_iron, cov, r_body, m - (r_body @ (r_ref_t @ m_world)[..., None])[..., 0] - hard_iron, eig
    return m_world, hard_iron, cov, nearest_rotation(mat), m - (r_ref_t @ m_world) @ mat.T - hard_iron, eig


def window_moments(t: FloatArray, m: FloatArray, r_ref_t: FloatArray, r_body: FloatArray, n_windows: int) -> tuple[FieldMoments, list[FieldMoments]]:
    """The whole's :class:`FieldMoments` and each of ``n_windows`` windows' (of the times ``t``), for a jackknife
    (:func:`jackknife_heading`, :func:`jackknife_mag_frame`)."""
    win = window_index(t, n_windows)
    parts = [field_moments(m[win == k], r_ref_t[win == k], r_body) for k in np.unique(win)]
    return functools.reduce(operator.add, parts), parts


def _own_frame(mo: FieldMoments, m_world: FloatArray, iterations: int = 30) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The magnetometer's own linear model ``m = M R_ref^T m_world + h`` (``det M = 1``), alternately fitted from
    the start ``m_world``: the field (reference world), ``M`` and ``h`` (device frame), microtesla.

    Each half is a linear least-squares problem, solved by its normal equations; their sums over the
    samples are the moments ``mo``, taken once, so an iteration costs nothing per sample."""
    second, cross, r_sum, m_sum = mo.second, mo.cross, mo.r_sum, mo.m_sum
    for _ in range(iterations):
        # M and h, with the field held: m = v M^T + h, v = R^T m_world
        v_sum = r_sum @ m_world
        gram = np.empty((4, 4))
        gram[:3, :3] = np.einsum("ajbk,j,k->ab", second, m_world, m_world)
        gram[:3, 3] = gram[3, :3] = v_sum
        gram[3, 3] = mo.n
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


def mag_delay(reference: AttitudeSeries, imu: ImuSeries, fit: GyroFit, lat_mag: float, r_body: FloatArray,
               settings: PhysicsSettings, iterations: int = 3, max_samples: int = 5000) -> tuple[float, float, float]:
    """The magnetometer's delay (seconds) beyond its declared ``lat_mag``, against the gyro's clock, its
    1-sigma (delete-one jackknife over ``n_windows`` stretches), and north's heading (degrees) with it.

    A magnetometer sample stamped ``t`` that measured the field at ``t - d`` leaves the residual
    ``r = -d dp/dtau`` against the field model ``p(tau)`` (:func:`fit_field`): Gauss-Newton on ``d``,
    refitting the field each step. Rotation is what makes the delay visible; without it the
    1-sigma is large. BROAD's magnetometer lags its gyro by 11.1 +- 0.1 ms (trial 02) and
    11.3 +- 0.2 ms (07; its residual 3.2 -> 1.9 uT); north moves by -0.46 and -0.01 deg with it.
    """
    settings = replace(settings, max_samples=min(settings.max_samples, max_samples))
    delay, sigma, step_s = 0.0, math.inf, 0.01
    north = math.nan
    for _ in range(iterations):
        _, m, r_ref_t, tau = mag_pairs(reference, imu, fit.offset_s, fit.drift_ppm, lat_mag + delay, settings)
        m_world, _, _, b_mag, res, _ = fit_field(m, r_ref_t, r_body, settings, own_frame=True)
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
        sigma = jackknife(leave_out - leave_out.mean())
    _, m, r_ref_t, _ = mag_pairs(reference, imu, fit.offset_s, fit.drift_ppm, lat_mag + delay, settings)
    m_world = fit_field(m, r_ref_t, r_body, settings, own_frame=True)[0]
    return delay, sigma, math.degrees(math.atan2(m_world[1], m_world[0]))


def jackknife_heading(windows: tuple[FieldMoments, list[FieldMoments]], settings: PhysicsSettings, *, own_frame: bool) -> float:
    """1-sigma (deg) of north's heading by a delete-one-window jackknife of the field fit over ``windows``
    (:func:`window_moments`; each leave-one-out fit from the whole's moments less the window's)."""
    whole, parts = windows
    start = solve_field(whole, settings, own_frame=own_frame)[0]
    headings = [math.atan2(mw[1], mw[0]) for mw in (solve_field(whole - part, settings, own_frame=own_frame, start=start)[0] for part in parts)]
    h = np.unwrap(np.array(headings))
    return jackknife_deg(h - h.mean())


def jackknife_mag_frame(windows: tuple[FieldMoments, list[FieldMoments]], b_mag: FloatArray, settings: PhysicsSettings) -> float:
    """1-sigma (deg) of the magnetometer's own frame ``b_mag`` by a delete-one-window jackknife of its fit over ``windows``
    (:func:`window_moments`)."""
    whole, parts = windows
    start = solve_field(whole, settings, own_frame=True)[0]  # each window's fit starts from the whole's field
    q_full = rot.from_matrix(b_mag)
    angles = [float(rot.angle_between(rot.from_matrix(nearest_rotation(_own_frame(whole - part, start)[1])), q_full)) for part in parts]
    return jackknife_deg(np.array(angles))
