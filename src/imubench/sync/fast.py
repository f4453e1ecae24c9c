"""The fast method: clock from frame-invariant angular-rate magnitudes, both rotations in closed form,
then a robust refinement of the rotations with the clock held fixed.

Model: ``q_ref(t_ref) = A q_dev(t_dev) B``, ``t_ref = offset + (1 + drift) t_dev``
(``A = q_world``, ``B = q_body``, :class:`~imubench.sync.alignment.Alignment`).

1. **Clock.** ``|w|`` of the device equals ``|w|`` of the reference body whatever ``A`` and
   ``B`` are. Both attitudes are resampled by SLERP onto uniform grids on their own clocks,
   differentiated by central differences (no half-sample delay), and their rate magnitudes
   smoothed by the same zero-phase Gaussian. A masked normalised cross-correlation (gaps
   and missing samples carry zero weight) gives the gross offset, refined below a sample by
   a parabola; a robust least-squares fit of ``(offset, drift)`` on the magnitudes refines
   it. The offsets of windows along the recording give the uncertainty; a drift whose
   uncertainty exceeds ``drift_resolution_ppm`` is reported as not identifiable and held at
   zero instead of reported as a number.
2. **Rotations in closed form.** ``A q_dev = q_ref B*`` is linear in ``(A, B*)``:
   ``[Q_R(q_dev), -Q_L(q_ref)] [A; B*] = 0`` for every pair; the null vector of the stacked
   system (the least eigenvector of its 8 x 8 normal matrix) gives both rotations for any
   rotations on SO(3), with no initial guess. Signs are made consistent and it is solved
   again.
3. **Refinement.** A robust (soft-L1) least-squares fit of both rotations on the attitude
   residuals, with the clock fixed (a free drift would soak up the estimator's heading drift).
4. **Observability and uncertainty.** A rotation about a single axis leaves the rotation
   about that axis undetermined between ``A`` and ``B`` (the aligned attitude is unaffected):
   detected from the spread of the reference's rotation axes and flagged; a known ``B`` (or
   ``A``) from another trial of the same rig removes it. Rotation uncertainties come from a
   bootstrap over windows of the closed-form normal matrices.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.filters import gaussian_smooth
from imubench.core.rates import body_rates
from imubench.core.resample import Interpolant, known_at, slerp
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.core.wahba import kabsch, least_excited, linear_map, nearest_rotation
from imubench.sync.alignment import INLIER_DEG, Alignment
from imubench.sync.clock import ClockFit, RateCorrelation, drift_flag, magnitude_offset, window_index, window_line_sigmas
from imubench.sync.methods import AlignMethod, AlignRequest, Fit, settings_of

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FastSettings:
    """Settings of the fast method (seconds, ppm).

    Attributes:
        rate_hz: the uniform grid both rate magnitudes are compared on.
        smooth_s: std of the Gaussian applied to both rate magnitudes (coarse clock).
        increment_s: baseline of the rotation increments that time the recording precisely.
        max_increments: at most this many increments, evenly strided (speed on fast devices).
        max_pairs: at most this many attitude pairs for the rotations, evenly strided.
        max_offset_s: largest clock offset searched (None: any offset with enough overlap).
        min_overlap: least overlap of the two recordings, as a fraction of the shorter.
        max_interval_s: longest device interval interpolated across.
        n_windows: windows for the clock and rotation uncertainties.
        drift_resolution_ppm: a drift with a larger uncertainty is not identifiable.
        single_axis_spread: below this spread of rotation axes the motion is single-axis.
        n_bootstrap: bootstrap draws for the rotation uncertainties.
        seed: the bootstrap's random seed.
        give_up_residual_deg: rotations fitted at the gross clock that leave more than this RMS angle (degrees) are
            not refined further: no fine clock makes such a pair fit (the acceptance test fails a fit at 30), so the
            fine clock and the uncertainties are not fitted and a failing fit fails fast (flag ``gave_up``).
    """

    rate_hz: float = 100.0
    smooth_s: float = 0.05
    increment_s: float = 0.5
    max_increments: int = 6000
    max_pairs: int = 5000
    max_offset_s: float | None = None
    min_overlap: float = 0.3
    max_interval_s: float = 0.25
    n_windows: int = 10
    drift_resolution_ppm: float = 20.0
    single_axis_spread: float = 0.05
    n_bootstrap: int = 200
    seed: int = 0
    give_up_residual_deg: float = 60.0


def rate_magnitude_at(reference: AttitudeSeries, t_ref: FloatArray, settings: FastSettings = FastSettings()) -> FloatArray:
    """The reference body's angular rate magnitude (rad/s; smoothed as the clock's rates are) at the
    reference times ``t_ref``; NaN where it is not known."""
    tr, wr = reference_rates(reference, settings)
    return np.interp(np.asarray(t_ref, dtype=float), tr, np.linalg.norm(wr, axis=1), left=np.nan, right=np.nan)


def reference_rates(reference: AttitudeSeries, settings: FastSettings = FastSettings()) -> tuple[FloatArray, FloatArray]:
    """The reference's grid (seconds) and smoothed body rates on it (rad/s, NaN where unknown) as the fast
    method uses them; computed once per fit and passed to the functions that take ``rates``."""
    return body_rates(reference, reference.t_s[0], settings.rate_hz, settings.smooth_s, settings.max_interval_s)


def rates_once(settings: FastSettings = FastSettings()) -> Callable[[AttitudeSeries], tuple[FloatArray, FloatArray]]:
    """:func:`reference_rates` of any series, computed once for each series object it is given (and that object kept
    while the function is): :func:`quick_residual_deg`'s, where the permutation check fits each stream of a pair three
    times, with the other as given and with it mistaken two ways (:func:`imubench.sync.gross.permutation_check`)."""
    done: dict[int, tuple[AttitudeSeries, tuple[FloatArray, FloatArray]]] = {}  # the series kept: no id is used again

    def rates(series: AttitudeSeries) -> tuple[FloatArray, FloatArray]:
        if id(series) not in done:
            done[id(series)] = (series, reference_rates(series, settings))
        return done[id(series)][1]

    return rates


def coarse_offset(reference: AttitudeSeries, device: AttitudeSeries, settings: FastSettings = FastSettings(), *,
                  rates: tuple[FloatArray, FloatArray] | None = None,
                  device_rates: tuple[FloatArray, FloatArray] | None = None) -> RateCorrelation:
    """The gross clock offset (drift 0) from the masked cross-correlation of rate magnitudes, its peak NCC and the curve.
    ``rates`` and ``device_rates``: :func:`reference_rates` of ``reference`` and of ``device``, if already computed."""
    fs = settings.rate_hz
    tr, wr = rates if rates is not None else reference_rates(reference, settings)
    td, wd = device_rates if device_rates is not None else body_rates(device, device.t_s[0], fs, settings.smooth_s, settings.max_interval_s)
    return magnitude_offset(np.linalg.norm(wr, axis=1), np.linalg.norm(wd, axis=1), tr[0] - td[0], fs, settings.smooth_s,
                            settings.min_overlap, (reference.source, device.source), "the recordings",
                            max_offset_s=settings.max_offset_s)


def _increments(device: AttitudeSeries, baseline_s: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Device rotation increments ``q(t1)* q(t2)`` (device body frame) over about ``baseline_s``, not across gaps."""
    t, q = device.t_s, device.q_wxyz
    j2 = np.searchsorted(t, t + baseline_s)
    ok = j2 < len(t)
    j1, j2 = np.flatnonzero(ok), j2[ok]
    ok = np.abs(t[j2] - t[j1] - baseline_s) < 0.5 * baseline_s
    if len(device.gap_t_s):
        g = np.searchsorted(device.gap_t_s, t[j1])
        ok &= np.searchsorted(device.gap_t_s, t[j2]) == g  # no gap inside
    j1, j2 = j1[ok], j2[ok]
    return t[j1], t[j2], rot.multiply(rot.conjugate(q[j1]), q[j2])


def _inverse_left_jacobian(r: FloatArray, *vs: FloatArray) -> list[FloatArray]:
    """``J_l(r)^-1 v`` per row for each ``v``: how a small rotation ``exp(v)`` applied on the left moves the
    rotation vector ``r`` (``log(exp(v) exp(r)) = r + J_l(r)^-1 v`` to first order). Angles are capped at
    3 rad, where the exact factor diverges (such residuals are outliers the robust weights all but ignore)."""
    theta = np.minimum(np.linalg.norm(r, axis=1), 3.0)[:, None]
    small = theta < 1e-4
    safe = np.where(small, 1.0, theta)
    c = np.where(small, 1.0 / 12.0, 1.0 / safe**2 - (1.0 + np.cos(safe)) / (2.0 * safe * np.sin(safe)))
    out = []
    for v in vs:
        rv = np.cross(r, v)
        out.append(v - 0.5 * rv + c * np.cross(r, rv))
    return out


#: Gauss-Newton iterations of a clock fit at most: a fit that has not converged by then stops, and its
#: acceptance test (:func:`imubench.sync.accept`) judges what it has.
CLOCK_ITERATIONS = 30


class _ClockProblem:
    """The increments' residuals ``rotvec((q_ref(tau1)* q_ref(tau2))* M)`` with ``tau = offset + (1 + drift 1e-6)
    t_dev``, and their analytic derivatives in the offset (s) and the drift (ppm): SLERP moves the reference
    at its interval's body rate ``w``, so moving ``tau2`` turns the residual's rotation by ``-w2 dtau2`` on
    the left and moving ``tau1`` by ``R(D*) w1 dtau1``. Zero residual and derivative where the reference is
    not known. The reference's intervals are prepared once (:class:`~imubench.core.resample.Interpolant`)."""

    def __init__(self, reference: AttitudeSeries, t1: FloatArray, t2: FloatArray, mapped: FloatArray, max_interval_s: float):
        self.interp = Interpolant(reference, max_interval_s)
        self.t1, self.t2, self.mapped = t1, t2, mapped

    def terms(self, offset: float, drift: float, idx: slice | NDArray[np.intp] = slice(None)):
        t1, t2 = self.t1[idx], self.t2[idx]
        k = 1.0 + drift * 1e-6
        n = len(t1)
        q, ok, w = self.interp.at(np.concatenate([offset + k * t1, offset + k * t2]))  # both ends at once
        q1, q2, w1, w2 = q[:n], q[n:], w[:n], w[n:]
        known = ok[:n] & ok[n:]
        ref_delta = rot.multiply(rot.conjugate(q1), q2)
        r = rot.to_rotvec(rot.multiply(rot.conjugate(ref_delta), self.mapped[idx]))
        j1, j2 = _inverse_left_jacobian(r, rot.rotate(rot.conjugate(ref_delta), w1), -w2)
        r[~known] = j1[~known] = j2[~known] = 0.0
        return r, np.stack([j1 + j2, 1e-6 * (t1[:, None] * j1 + t2[:, None] * j2)], axis=2)  # (N, 3), (N, 3, 2)

    def fit(self, offset: FloatArray | float, drift: float, scale: float, *, free_drift: bool = True,
            group: NDArray[np.intp] | None = None, iterations: int = CLOCK_ITERATIONS) -> tuple[FloatArray, float]:
        """Robust (soft-L1 per component, scale ``scale``) Levenberg-Marquardt from ``(offset, drift)``: the
        same objective as ``scipy.optimize.least_squares`` with ``loss="soft_l1"``, the Jacobian in closed
        form. With ``free_drift`` False the drift is held. With ``group`` (an index per increment, -1 for
        none), one offset per group is fitted, each on its own increments (``offset``: their start values),
        all in the same evaluations; returns the offsets (an array with ``group``) and the drift."""
        if group is None:
            group = np.zeros(len(self.t1), dtype=np.intp)
        idx = np.flatnonzero(group >= 0)
        gi = group[idx]
        n_groups = int(gi.max()) + 1 if len(gi) else 0
        if free_drift and n_groups != 1:
            raise ImubenchError("a clock fit frees the drift for one group of increments only")
        offsets = np.broadcast_to(np.asarray(offset, float), (n_groups,)).copy()

        def evaluate(offsets, drift):
            r, jac = self.terms(offsets[gi], drift, idx)
            z = (r / scale) ** 2
            cost = np.bincount(gi, np.sum(2.0 * scale**2 * (np.sqrt(1.0 + z) - 1.0), axis=1), minlength=n_groups)
            return cost, r, jac, 1.0 / np.sqrt(1.0 + z)

        cost, r, jac, w = evaluate(offsets, drift)
        damping = np.full(n_groups, 1e-6)
        active = np.ones(n_groups, bool)
        for _ in range(iterations):
            if free_drift:  # one group: the 2 x 2 normal equations, columns scaled
                flat = jac.reshape(-1, 2)
                h = (flat * w.reshape(-1, 1)).T @ flat
                g = flat.T @ (w * r).ravel()
                d = np.sqrt(np.maximum(np.diag(h), 1e-300))
                step = -np.linalg.solve(h / np.outer(d, d) + damping[0] * np.eye(2), g / d) / d
                trial_offsets, trial_drift = offsets + step[0], drift + step[1]
                small = abs(step[0]) < 1e-8 and abs(step[1]) < 1e-4
            else:  # an offset per group
                j = jac[:, :, 0]
                h = np.bincount(gi, np.sum(w * j * j, axis=1), minlength=n_groups)
                g = np.bincount(gi, np.sum(w * j * r, axis=1), minlength=n_groups)
                step = np.where(active & (h > 0), -g / np.maximum(h * (1.0 + damping), 1e-300), 0.0)
                trial_offsets, trial_drift = offsets + step, drift
                small = bool(np.all(np.abs(step) < 1e-8))
            new = evaluate(trial_offsets, trial_drift)
            better = new[0] <= cost
            stalled = bool(np.all(cost - new[0] <= 1e-9 * cost))  # ftol: a fit that no longer improves stops (a failing one early)
            if free_drift:
                better = np.full(1, bool(better[0]))
                if better[0]:
                    offsets, drift = trial_offsets, trial_drift
                    cost, r, jac, w = new
            else:  # each group keeps its own step or not
                offsets = np.where(better, trial_offsets, offsets)
                keep = better[gi]
                cost = np.where(better, new[0], cost)
                r, jac, w = (np.where(keep[:, None], a, b) if a.ndim == 2 else np.where(keep[:, None, None], a, b)
                             for a, b in ((new[1], r), (new[2], jac), (new[3], w)))
            damping = np.where(better, np.maximum(damping / 10.0, 1e-9), damping * 10.0)
            active &= damping <= 1e6
            if (small and better.all()) or (stalled and better.all()) or not active.any():
                break
        return offsets, float(drift)


def estimate_clock(
    reference: AttitudeSeries, device: AttitudeSeries, q_body: FloatArray, settings: FastSettings = FastSettings(),
    start: tuple[float, float] | None = None,
) -> ClockFit:
    """The device clock relative to the reference, from rotation increments.

    ``q_ref(t1)* q_ref(t2) = B* (q_dev(t1')* q_dev(t2')) B`` whatever ``q_world`` is: rotation
    increments over ``increment_s`` compare the two bodies' motion, immune to the device's
    earth frame and to slow heading drift of its estimator, with far more timing information
    than rates. ``(offset, drift)`` come from a robust Gauss-Newton fit with analytic derivatives
    starting at ``start`` (default: :func:`coarse_offset`); windows along the recording give the
    uncertainty.
    """
    peak = np.nan
    if start is None:
        coarse = coarse_offset(reference, device, settings)
        start, peak = (coarse.offset_s, 0.0), coarse.peak
    t1, t2, delta = _increments(device, settings.increment_s)
    mapped_t1 = start[0] + (1.0 + start[1] * 1e-6) * t1
    overlap = (mapped_t1 >= reference.t_s[0] - 1.0) & (mapped_t1 <= reference.t_s[-1] + 1.0)  # 1 s of slack for the clock to move
    t1, t2, delta = t1[overlap], t2[overlap], delta[overlap]
    stride = max(1, int(np.ceil(len(t1) / settings.max_increments)))
    t1, t2, delta = t1[::stride], t2[::stride], delta[::stride]
    if len(t1) < 10:
        raise ImubenchError(f"fewer than 10 device rotation increments over {settings.increment_s} s", source=device.source)
    b = np.asarray(q_body, float)
    mapped = rot.multiply(rot.multiply(rot.conjugate(b), delta), b)  # in the reference body frame
    problem = _ClockProblem(reference, t1, t2, mapped, settings.max_interval_s)

    r0, _ = problem.terms(*start)
    used = np.linalg.norm(r0, axis=1) > 0
    scale = 3.0 * max(float(np.median(np.linalg.norm(r0[used], axis=1))) if used.any() else 0.0, 1e-5)  # robust to outliers only
    (offset,), drift = problem.fit(start[0], start[1], scale)
    offset = float(offset)
    t_mid = offset + t1 * (1 + drift * 1e-6)
    edges = np.linspace(t_mid[0], t_mid[-1], settings.n_windows + 1)
    window = np.clip(np.searchsorted(edges, t_mid, side="right") - 1, 0, settings.n_windows - 1)
    window[t_mid >= edges[-1]] = -1  # the last increment ends the last window (half-open windows)
    counts = np.bincount(window[window >= 0], minlength=settings.n_windows)
    used_windows = np.flatnonzero(counts >= 10)
    relabel = np.full(settings.n_windows, -1)
    relabel[used_windows] = np.arange(len(used_windows))
    group = np.where(window >= 0, relabel[np.maximum(window, 0)], -1)
    centres = 0.5 * (edges[:-1] + edges[1:])[used_windows]
    # each window's offset at t_dev = 0, the drift held
    offs, _ = problem.fit(offset, drift, scale, free_drift=False, group=group, iterations=5) if len(used_windows) else (np.empty(0), drift)
    sigma_slope, sigma_mean = window_line_sigmas(np.array(centres), np.array(offs))
    window_drift = drift
    drift_sigma = float(sigma_slope * 1e6)
    identifiable = drift_sigma <= settings.drift_resolution_ppm
    if not identifiable:  # hold the drift at zero: the recording cannot measure it
        (offset,), drift = problem.fit(offset, 0.0, scale, free_drift=False)
        offset = float(offset)
    t_dev_mid = float(np.mean(t1))
    offset_sigma = float(np.sqrt(sigma_mean**2 + (t_dev_mid * sigma_slope) ** 2)) if identifiable else float(sigma_mean)
    k = 1.0 + window_drift * 1e-6  # the windows' offsets are at device time 0 with this drift held
    windows = tuple((float((c - o) / k), float(c - (c - o) / k)) for c, o in zip(centres, offs))
    return ClockFit(offset, drift, offset_sigma, drift_sigma, bool(identifiable), peak, int(len(offs)), windows=windows)


def _pairs(reference: AttitudeSeries, device: AttitudeSeries, clock: ClockFit, max_pairs: int):
    """(reference time, q_ref, q_dev) at the device's own samples: the dense reference is interpolated
    (by SLERP, not across its gaps), never the sparser, irregular device."""
    t_ref = clock.offset_s + (1.0 + clock.drift_ppm * 1e-6) * device.t_s
    ref_interval = max(3.0 * float(np.median(np.diff(reference.t_s))), 1e-9)
    known = known_at(reference, t_ref, max_interval_s=ref_interval)
    if known.sum() < 10:
        raise ImubenchError("fewer than 10 device samples overlap the reference once synchronised", source=device.source)
    idx = np.flatnonzero(known)
    idx = idx[:: max(1, int(np.ceil(len(idx) / max_pairs)))]  # evenly strided: neighbours at 286 Hz carry no new information
    q_ref = slerp(reference, t_ref[idx], max_interval_s=ref_interval).series.q_wxyz
    return t_ref[idx], rot.continuous(q_ref), rot.continuous(device.q_wxyz[idx])


def _stack(q_ref: FloatArray, q_dev: FloatArray) -> FloatArray:
    """Per pair the 4 x 8 block ``[Q_R(q_dev), -Q_L(q_ref)]`` (N, 4, 8)."""
    w, x, y, z = q_dev.T
    qr = np.stack([np.stack([w, -x, -y, -z], -1), np.stack([x, w, z, -y], -1), np.stack([y, -z, w, x], -1), np.stack([z, y, -x, w], -1)], 1)
    w, x, y, z = q_ref.T
    ql = np.stack([np.stack([w, -x, -y, -z], -1), np.stack([x, w, -z, y], -1), np.stack([y, z, w, -x], -1), np.stack([z, -y, x, w], -1)], 1)
    return np.concatenate([qr, -ql], axis=2)


def _solve(normal: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``A``, ``B`` from the least eigenvector of the 8 x 8 normal matrix; and its eigenvalues."""
    vals, vecs = np.linalg.eigh(normal)
    v = vecs[:, 0]
    a, b_conj = v[:4], v[4:]
    a, b = a / np.linalg.norm(a), rot.conjugate(b_conj / np.linalg.norm(b_conj))
    return a, b, vals


def closed_form_rotations(q_ref: FloatArray, q_dev: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``A, B`` with ``q_ref ~ A q_dev B`` from paired samples in time order, for any rotations; and the
    normal matrix's eigenvalues. Both series are made sign-continuous first (``q`` and ``-q`` are the
    same rotation, but the linear system needs one sign relation throughout)."""
    q_ref, q_dev = rot.continuous(q_ref), rot.continuous(q_dev)
    blocks = _stack(q_ref, q_dev)
    a, b, vals = _solve(np.einsum("nij,nik->jk", blocks, blocks))
    signs = np.sign(np.einsum("ij,ij->i", rot.multiply(rot.multiply(a, q_dev), b), q_ref))
    if (signs < 0).any():  # a sign flip (across a gap) breaks the linear system: fix it and solve again
        blocks = _stack(q_ref * np.where(signs < 0, -1.0, 1.0)[:, None], q_dev)
        a, b, vals = _solve(np.einsum("nij,nik->jk", blocks, blocks))
    return a, b, vals


def _refine(q_ref: FloatArray, q_dev: FloatArray, a: FloatArray, b: FloatArray, fixed: str | None, iterations: int = 20):
    """Robust Gauss-Newton (soft-L1 weights, Levenberg damping) on ``A <- A exp(da)``, ``B <- exp(db) B``.

    With the error ``E = q_ref* A q_dev B``, ``exp(da)`` acts on ``E`` from the left in the frame
    of ``q_ref* A`` and ``exp(db)`` from the right in the frame of ``B*``, so to first order
    ``rotvec(E) + R(q_ref* A) da + R(B*) db``: the Jacobian is two rotation matrices per pair.
    """
    free = [i for i, name in ((0, "world"), (1, "body")) if fixed not in (name, "both")]
    ref_conj = rot.conjugate(q_ref)
    r_ref = rot.to_matrix(q_ref)  # J_world = R(q_ref)^T R(A) and J_body = R(B)^T: the normal equations need sum w R(q_ref) only
    n = len(q_ref)
    for _ in range(iterations):
        r = rot.to_rotvec(rot.multiply(ref_conj, rot.multiply(rot.multiply(a, q_dev), b)))
        norm = np.linalg.norm(r, axis=1)
        scale = max(float(np.median(norm)), 1e-6)
        w = 1.0 / np.sqrt(1.0 + (norm / scale) ** 2)  # soft-L1
        r_a, r_b = rot.to_matrix(a), rot.to_matrix(b)
        sw = float(w.sum())
        m = (w @ r_ref.reshape(n, 9)).reshape(3, 3)  # sum w R(q_ref)
        ga = r_a.T @ (r_ref.transpose(1, 0, 2).reshape(3, 3 * n) @ (w[:, None] * r).ravel())  # sum w J_world^T r
        gb = r_b @ (w @ r)  # sum w J_body^T r
        blocks = {(0, 0): sw * np.eye(3), (1, 1): sw * np.eye(3), (0, 1): r_a.T @ m @ r_b.T}
        blocks[(1, 0)] = blocks[(0, 1)].T
        H = np.block([[blocks[(i, j)] for j in free] for i in free])
        g = np.concatenate([(ga, gb)[i] for i in free])
        step = -np.linalg.solve(H + 1e-9 * np.trace(H) * np.eye(len(g)), g)
        for k, i in enumerate(free):
            d = step[3 * k : 3 * k + 3]
            if i == 0:
                a = rot.multiply(a, rot.from_rotvec(d))
            else:
                b = rot.multiply(rot.from_rotvec(d), b)
        if np.abs(step).max() < 1e-8:  # 6e-7 deg: iterating on changes nothing a score shows
            break
    return a, b


def rotation_axis_spread(reference: AttitudeSeries, settings: FastSettings = FastSettings(), *,
                         rates: tuple[FloatArray, FloatArray] | None = None) -> tuple[float, FloatArray]:
    """How far the reference's rotation axes spread (sqrt of the second over the first eigenvalue of
    sum w w^T, body frame) and the dominant axis. Near 0: a rotation about one axis.

    The rates are smoothed as the clock's are (a Gaussian of ``settings.smooth_s``): marker noise
    differentiated at 200 Hz would otherwise spread a single-axis rotation's axes (trial D: 0.06
    raw, 0.002 smoothed; free rotations: 0.6).
    """
    _, w = rates if rates is not None else reference_rates(reference, settings)
    w = w[np.isfinite(w).all(axis=1)]
    if len(w) < 3:
        raise ImubenchError("too few reference samples to tell the motion's rotation axes", source=reference.source)
    vals, vecs = np.linalg.eigh(w.T @ w)
    return float(np.sqrt(max(vals[1], 0.0) / max(vals[2], 1e-300))), vecs[:, 2]


def body_from_gyro(reference: AttitudeSeries, gyro: ImuSeries, offset_s: float, drift_ppm: float, settings: FastSettings = FastSettings(),
                   *, rates: tuple[FloatArray, FloatArray] | None = None) -> FloatArray:
    """``q_body`` from angular rates alone: ``w_dev = R_body w_ref + bias`` is a Wahba problem.

    The reference body rate (central differences of its attitude) and the device's raw gyro,
    both smoothed by the same Gaussian, are matched on the reference clock. Rates about all three
    axes give the gyro's frame (the rotation nearest the linear map between them, as physics
    takes it: no spread of the motion over the axes biases it); otherwise a Kabsch fit (the
    centring absorbs the gyro bias), and a single-axis motion leaves the rotation about its axis
    open, as for attitudes. The device's attitude errors cannot bias this ``q_body``.
    """
    tr, wr = rates if rates is not None else reference_rates(reference, settings)
    t_ref = offset_s + (1.0 + drift_ppm * 1e-6) * gyro.t_s
    dt = float(np.median(np.diff(gyro.t_s)))
    w_dev = gaussian_smooth(gyro.gyr_rad_s, settings.smooth_s / dt, axis=0, mode="nearest")
    w_ref = np.column_stack([np.interp(t_ref, tr, wr[:, k], left=np.nan, right=np.nan) for k in range(3)])
    ok = np.isfinite(w_ref).all(axis=1)
    if ok.sum() < 10:
        raise ImubenchError("fewer than 10 gyro samples overlap the reference", source=gyro.source)
    weights = np.ones(int(ok.sum()))
    if least_excited(w_ref[ok], weights) >= settings.single_axis_spread:  # the gyro's frame: nearest its axes
        return rot.from_matrix(nearest_rotation(linear_map(w_ref[ok], w_dev[ok], weights)[0]))
    r, _ = kabsch(w_ref[ok], w_dev[ok][None], weights[None])
    return rot.from_matrix(r[0])


def align_fast(
    reference: AttitudeSeries,
    device: AttitudeSeries,
    settings: FastSettings = FastSettings(),
    *,
    q_body: FloatArray | None = None,
    q_world: FloatArray | None = None,
    gyro: ImuSeries | None = None,
) -> Alignment:
    """Clock, ``q_world`` and ``q_body`` of ``device`` (``q_devearth_dev``) against ``reference``
    (``q_refworld_refbody``). A known ``q_body`` or ``q_world`` (from another trial of the same rig)
    is held; the other is estimated. With the device's raw ``gyro`` (same clock and frame as
    ``device``), ``q_body`` comes from angular rates alone (:func:`body_from_gyro`)."""
    start = time.perf_counter()
    rates = reference_rates(reference, settings)
    coarse = coarse_offset(reference, device, settings, rates=rates)  # the gross offset, from rate magnitudes
    offset0, peak = coarse.offset_s, coarse.peak
    if gyro is not None and q_body is None:
        q_body = body_from_gyro(reference, gyro, offset0, 0.0, settings, rates=rates)
        clock0 = estimate_clock(reference, device, q_body, settings, start=(offset0, 0.0))
        q_body = body_from_gyro(reference, gyro, clock0.offset_s, clock0.drift_ppm, settings, rates=rates)
    fixed = "both" if (q_body is not None and q_world is not None) else "body" if q_body is not None else "world" if q_world is not None else None
    spread, axis = rotation_axis_spread(reference, settings, rates=rates)
    single_axis = spread < settings.single_axis_spread

    def rotations(clock):
        t, q_ref, q_dev = _pairs(reference, device, clock, settings.max_pairs)
        if fixed is None:
            a, b, _ = closed_form_rotations(q_ref, q_dev)
        elif fixed == "body":
            b = np.asarray(q_body, float)
            a = rot.mean_rotation(rot.multiply(q_ref, rot.conjugate(rot.multiply(q_dev, b))))
        elif fixed == "world":
            a = np.asarray(q_world, float)
            b = rot.mean_rotation(rot.multiply(rot.conjugate(rot.multiply(a, q_dev)), q_ref))
        else:
            a, b = np.asarray(q_world, float), np.asarray(q_body, float)
        if fixed != "both":
            a, b = _refine(q_ref, q_dev, a, b, fixed)
        return t, q_ref, q_dev, a, b

    # pass 1: rotations at the gross offset; pass 2: the clock from rotation increments through q_body
    def left_deg(q_ref, q_dev, a, b):  # the angle each pair leaves between the reference and the aligned device, deg
        return np.degrees(rot.angle_between(q_ref, rot.multiply(rot.multiply(a, q_dev), b)))

    gross = ClockFit(offset0, 0.0, np.nan, np.nan, False, peak, 0)
    t, q_ref, q_dev, a, b = rotations(gross)
    residual = left_deg(q_ref, q_dev, a, b)
    first = float(np.sqrt(np.mean(residual**2)))
    gave_up = fixed != "both" and first > settings.give_up_residual_deg  # no clock makes these attitudes fit: fail fast
    flags = []
    if gave_up:
        clock = gross
        flags.append(f"gave_up: at the gross clock the fitted rotations leave {first:.1f} deg RMS (over "
                     f"{settings.give_up_residual_deg:g}): the fine clock and the uncertainties were not fitted")
    else:
        clock = estimate_clock(reference, device, b, settings, start=(offset0, 0.0))
        t, q_ref, q_dev, a, b = rotations(clock)
        residual = left_deg(q_ref, q_dev, a, b)
    sig_world, sig_body = _bootstrap(t, q_ref, q_dev, a, b, settings) if fixed is None and not gave_up else (np.nan, np.nan)
    if single_axis and fixed is None:
        flags.append("single_axis: the rotation about the motion's axis is split arbitrarily between q_world and q_body")
        sig_world = sig_body = np.nan
    if not clock.drift_identifiable and not gave_up:
        flags.append(drift_flag(clock.drift_sigma_ppm, settings.drift_resolution_ppm))
    return Alignment(
        a if a[0] >= 0 else -a,
        b if b[0] >= 0 else -b,
        clock.offset_s,
        clock.drift_ppm,
        "fast",
        uncertainty={
            "offset_s": clock.offset_sigma_s,
            "drift_ppm": clock.drift_sigma_ppm,
            "world_deg": float(sig_world),
            "body_deg": float(sig_body),
        },
        diagnostics={
            "observable": not (single_axis and fixed is None),
            "axis_spread": spread,
            "motion_axis_refbody": axis.tolist(),
            "drift_identifiable": clock.drift_identifiable,
            "peak_correlation": peak,
            "clock_windows": clock.n_windows,
            "clock_window_offsets": [list(w) for w in clock.windows],
            "n_pairs": int(len(t)),
            "residual_rms_deg": float(np.sqrt(np.mean(residual**2))),
            "inlier_fraction": float(np.mean(residual < INLIER_DEG)),
            "held": fixed or "",
            "body_from": "gyro" if gyro is not None else ("held" if fixed in ("body", "both") else "attitude"),
        },
        flags=tuple(flags),
        runtime_s=time.perf_counter() - start,
        curves={"rate_correlation": coarse.curve()},
    )


def quick_residual_deg(reference: AttitudeSeries, device: AttitudeSeries, settings: FastSettings = FastSettings(), *,
                       rates_of: Callable[[AttitudeSeries], tuple[FloatArray, FloatArray]] | None = None) -> float:
    """The RMS angle (deg) left between ``reference`` (``q_refworld_refbody``) and ``device`` (``q_devearth_dev``)
    by the closed-form ``q_world`` and ``q_body`` at the coarse clock offset (rate magnitudes; no fine clock, no drift, no uncertainties): what a pair's fit leaves,
    cheaply, to compare pairs by (:func:`imubench.sync.gross.permutation_check`). ``rates_of``: each series' rates
    (:func:`rates_once`, when several pairs share a series); computed here by default."""
    rates_of = rates_of or (lambda series: reference_rates(series, settings))
    coarse = coarse_offset(reference, device, settings, rates=rates_of(reference), device_rates=rates_of(device))
    _, q_ref, q_dev = _pairs(reference, device, ClockFit(coarse.offset_s, 0.0, np.nan, np.nan, False, coarse.peak, 0), min(settings.max_pairs, 2000))
    a, b, _ = closed_form_rotations(q_ref, q_dev)
    return rot.rms_angle_between(q_ref, rot.multiply(rot.multiply(a, q_dev), b), degrees=True)


def _bootstrap(t, q_ref, q_dev, a, b, settings: FastSettings) -> tuple[float, float]:
    """RMS deviation (deg) of the closed-form rotations over bootstrap resamples of windows."""
    signs = np.where(np.einsum("ij,ij->i", rot.multiply(rot.multiply(a, q_dev), b), q_ref) < 0, -1.0, 1.0)
    blocks = _stack(q_ref * signs[:, None], q_dev)
    win = window_index(t, settings.n_windows)
    normals = np.stack([np.einsum("nij,nik->jk", blocks[win == k], blocks[win == k]) for k in range(settings.n_windows)])
    rng = np.random.default_rng(settings.seed)
    picks = rng.integers(0, settings.n_windows, (settings.n_bootstrap, settings.n_windows))
    _, vecs = np.linalg.eigh(normals[picks].sum(axis=1))  # every draw's normal matrix at once
    v = vecs[:, :, 0]
    aa = v[:, :4] / np.linalg.norm(v[:, :4], axis=1, keepdims=True)
    bb = rot.conjugate(v[:, 4:] / np.linalg.norm(v[:, 4:], axis=1, keepdims=True))
    dw, db = rot.angle_between(aa, a), rot.angle_between(bb, b)
    return float(np.degrees(np.sqrt(np.mean(np.square(dw))))), float(np.degrees(np.sqrt(np.mean(np.square(db)))))


def _fit(request: AlignRequest) -> Fit:
    """The fast method on one device: the saved rotations held that ``options.hold`` names, q_body from the gyro
    with ``body_from="gyro"``; an attitude-only pair is tested against the common mistakes."""
    from imubench.sync.gross import permutation_check

    held, options = request.held, request.options
    settings = settings_of(request, FastSettings)
    al = align_fast(
        request.reference,
        request.device,
        settings,
        q_body=held.q_body if held is not None and options.hold in ("both", "body") else None,
        q_world=held.q_world if held is not None and options.hold in ("both", "world") else None,
        gyro=request.raw if options.body_from == "gyro" else None,
    )
    if request.raw is None and held is None:  # attitudes alone: no gyro to check them, so the common mistakes are refitted
        rates = rates_once(settings)  # each of the pair's streams is refitted three times
        mistaken = permutation_check(request.reference, request.device, al, lambda r, d: quick_residual_deg(r, d, settings, rates_of=rates))
        if mistaken:
            al = dataclasses.replace(al, status="failed", failure=al.failure + mistaken)
    return Fit(al)


#: The fast method in :data:`imubench.sync.methods.METHODS`.
METHOD = AlignMethod("fast", "estimate clock and frames (docs/sync.md)", _fit, holds=True, fits_part=True, uses_gyro=True,
                     fitted=True, centred=True, settings_type=FastSettings, threads=True)
