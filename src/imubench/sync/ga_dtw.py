"""The paper's method (sections 3.2-3.4): a genetic algorithm over pairs of unit quaternions whose
fitness is the Dynamic-Time-Warped distance between the Vicon attitude and the rotated device
attitude.

* Gross offset first: the device is shifted by the rate-magnitude cross-correlation of
  :func:`imubench.sync.fast.coarse_offset` (the paper's GA has no clock), resampled by SLERP
  onto the reference's timestamps, and the samples both know are kept.
* Fitness (eq. 18, sign-correct): ``sqrt(D / (n + m))`` of the banded DTW of ``q_ref`` and
  ``A q_dev B`` with ``d^2 = 2 - 2 |p . q|`` and the symmetric2 step pattern
  (:mod:`imubench.sync.dtw_kernel`): the RMS quaternion distance along the warp. The
  Sakoe-Chiba band (``band_s``) only has to hold the leftover warp after the gross offset;
  the winner's path is checked against the band edge.
* GA: ``population`` pairs drawn uniformly on SO(3); each generation the better half is kept
  and the other half bred: two parents from the better half, each gene (``A``, ``B``) a SLERP
  blend of the parents' with a uniform random weight (crossover), then, with probability
  ``mutation_probability``, turned by a random rotation whose RMS angle decays geometrically
  from ``mutation_start_deg`` to ``mutation_end_deg`` over the generations (the paper names no
  mutation: this one is imubench's). 500 x 200 as in the paper: 50,500 fitness evaluations.
* Output: the best pair, and the clock implied by the winner's warp path (a straight line
  fitted to the matched times, weighted by the squared angular rate: at rest every warp
  costs the same), with the path itself for figures.

DTW can warp away a device's genuine lag and glitches, so the GA+DTW score under-reports
errors (docs/sync.md measures by how much).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.resample import slerp, slerp_or_nan
from imubench.core.series import AttitudeSeries
from imubench.sync.alignment import Alignment
from imubench.sync.fast import FastSettings, coarse_offset, rotation_axis_spread
from imubench.sync.methods import AlignMethod, AlignRequest, Fit, settings_of

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class GaDtwSettings:
    """Settings of GA+DTW (the paper's population and generations by default).

    Attributes beyond the paper's: ``band_s``, the Sakoe-Chiba half-width (seconds); ``max_rate_hz``, the fitness runs on every k-th reference sample so that it
    sees at most this rate (None: the reference's own rate; a deviation from the paper, whose
    effect docs/sync.md measures); ``early_abandon``, stop a candidate's DTW once it cannot
    survive the generation (the winner and the survivors are exactly those of the full
    evaluation: a test holds them equal).
    """

    population: int = 500
    generations: int = 200
    band_s: float = 0.25
    mutation_probability: float = 0.5
    mutation_start_deg: float = 10.0
    mutation_end_deg: float = 0.05
    max_interval_s: float = 0.25
    seed: int = 0
    max_rate_hz: float | None = 100.0
    early_abandon: bool = True


@dataclass(frozen=True)
class GaDtwResult:
    """The alignment, the winner's warp path (reference and device times, seconds) and the GA's history."""

    alignment: Alignment
    path_t_ref_s: FloatArray
    path_t_dev_s: FloatArray
    best_fitness: FloatArray

    def on_original_times(self, ref_base_s: float, dev_base_s: float, alignment: Alignment) -> "GaDtwResult":
        """The result with its warp path on the recording's own times (the fit ran on times less these bases)."""
        return replace(self, alignment=alignment, path_t_ref_s=self.path_t_ref_s + ref_base_s,
                                   path_t_dev_s=self.path_t_dev_s + dev_base_s)

    def warped(self, reference: AttitudeSeries, device: AttitudeSeries) -> tuple[FloatArray, FloatArray]:
        """The paper's way of scoring: each reference sample (``q_refworld_refbody``) paired with the aligned
        device attitude (``q_world q_dev q_body``) the warp path matches it to, instead of the device at the
        clock line's time. Returns both, (N, 4), for the path's pairs; DTW may pair away a lag."""
        q_ref = slerp_or_nan(reference, self.path_t_ref_s, np.inf)  # path times repeat where the warp stalls
        q_dev = slerp_or_nan(device, self.path_t_dev_s, np.inf)
        ok = np.isfinite(q_ref).all(axis=1) & np.isfinite(q_dev).all(axis=1)
        a = self.alignment
        return q_ref[ok], rot.multiply(rot.multiply(a.q_world, q_dev[ok]), a.q_body)


def _blend(p: FloatArray, q: FloatArray, u: FloatArray) -> FloatArray:
    """Row-wise SLERP from ``p`` to ``q`` by ``u`` (the shorter way)."""
    q = np.where((np.einsum("ij,ij->i", p, q) < 0)[:, None], -q, q)
    rel = rot.multiply(rot.conjugate(p), q)
    return rot.multiply(p, rot.from_rotvec(rot.to_rotvec(rel) * u[:, None]))


def _laplace_sigmas(ref: FloatArray, dev: FloatArray, a: FloatArray, b: FloatArray, band: int, step_deg: float = 0.2) -> tuple[float, float]:
    """1-sigma angles (deg) of ``A`` and ``B`` from the curvature of the DTW cost at the winner.

    The cost ``D`` (a weighted sum of ``d^2`` over ``n + m`` weights) is a least-squares sum, so
    ``cov = 2 s^2 H^-1`` with ``H`` its finite-difference Hessian over the six rotation-vector
    perturbations (``A exp(da)``, ``exp(db) B``) and ``s^2 = D / (n + m - 6)``: a Gauss-Newton
    uncertainty, optimistic where errors are correlated in time (estimator errors are).
    """
    from imubench.sync.dtw_kernel import batch_cost

    h = np.radians(step_deg)
    offsets = [np.zeros(6)]
    for i in range(6):
        for si in (1, -1):
            e = np.zeros(6)
            e[i] = si * h
            offsets.append(e)
    for i in range(6):
        for j in range(i + 1, 6):
            for si, sj in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                e = np.zeros(6)
                e[i], e[j] = si * h, sj * h
                offsets.append(e)
    p = np.array(offsets)
    A = rot.multiply(np.tile(a, (len(p), 1)), rot.from_rotvec(p[:, :3]))
    B = rot.multiply(rot.from_rotvec(p[:, 3:]), np.tile(b, (len(p), 1)))
    cost = batch_cost(ref, dev, np.ascontiguousarray(A), np.ascontiguousarray(B), band, 2.0)
    f0 = cost[0]
    lookup = {tuple(np.round(o / h).astype(int)): c for o, c in zip(p, cost)}
    H = np.empty((6, 6))
    for i in range(6):
        ei = np.zeros(6, int)
        ei[i] = 1
        H[i, i] = (lookup[tuple(ei)] - 2 * f0 + lookup[tuple(-ei)]) / h**2
        for j in range(i + 1, 6):
            ej = np.zeros(6, int)
            ej[j] = 1
            H[i, j] = H[j, i] = (lookup[tuple(ei + ej)] - lookup[tuple(ei - ej)] - lookup[tuple(-ei + ej)] + lookup[tuple(-ei - ej)]) / (4 * h**2)
    s2 = f0 / (len(ref) + len(dev) - 6)
    try:
        cov = 2.0 * s2 * np.linalg.inv(H)
    except np.linalg.LinAlgError:
        return float("nan"), float("nan")
    d = np.diag(cov)
    if (d[:3] < 0).any() or (d[3:] < 0).any():
        return float("nan"), float("nan")
    return float(np.degrees(np.sqrt(d[:3].sum()))), float(np.degrees(np.sqrt(d[3:].sum())))


def align_ga_dtw(reference: AttitudeSeries, device: AttitudeSeries, settings: GaDtwSettings = GaDtwSettings(), *,
                 progress: Callable[[int, int], None] | None = None) -> GaDtwResult:
    """GA+DTW alignment of ``device`` (``q_devearth_dev``) against ``reference`` (``q_refworld_refbody``).
    ``progress(done, total)`` is called after the first population and after every generation."""
    from imubench.sync.dtw_kernel import band_path, batch_fitness

    start = time.perf_counter()
    coarse = coarse_offset(reference, device, FastSettings(max_interval_s=settings.max_interval_s))
    offset0, peak = coarse.offset_s, coarse.peak
    stride = 1
    if settings.max_rate_hz is not None:
        ref_rate = 1.0 / float(np.median(np.diff(reference.t_s)))
        stride = max(1, int(np.ceil(ref_rate / settings.max_rate_hz - 1e-9)))
    t_fit = reference.t_s[::stride]
    res = slerp(device, t_fit - offset0, max_interval_s=settings.max_interval_s)
    if res.keep.sum() < 100:
        raise ImubenchError("fewer than 100 reference samples overlap the device after the gross offset", source=device.source)
    t_ref = t_fit[res.keep]
    ref = np.ascontiguousarray(reference.q_wxyz[::stride][res.keep])
    dev = np.ascontiguousarray(res.series.q_wxyz)
    rate = 1.0 / float(np.median(np.diff(t_ref)))
    band = max(1, int(round(settings.band_s * rate)))
    rng = np.random.default_rng(settings.seed)
    P, half = settings.population, settings.population // 2
    A, B = rot.random(P, rng), rot.random(P, rng)
    fit = batch_fitness(ref, dev, A, B, band)
    total = settings.generations + 1
    if progress is not None:
        progress(1, total)
    history = []
    decay = (settings.mutation_end_deg / settings.mutation_start_deg) ** (1.0 / max(1, settings.generations - 1))
    for g in range(settings.generations):
        order = np.argsort(fit)
        A, B, fit = A[order], B[order], fit[order]
        history.append(fit[0])
        n_new = P - half
        p1, p2 = rng.integers(0, half, n_new), rng.integers(0, half, n_new)
        A_new = _blend(A[p1], A[p2], rng.uniform(size=n_new))
        B_new = _blend(B[p1], B[p2], rng.uniform(size=n_new))
        sigma = np.radians(settings.mutation_start_deg * decay**g) / np.sqrt(3.0)
        for gene in (A_new, B_new):
            mutate = rng.uniform(size=n_new) < settings.mutation_probability
            gene[mutate] = rot.multiply(gene[mutate], rot.from_rotvec(rng.normal(0.0, sigma, (mutate.sum(), 3))))
        A[half:], B[half:] = A_new, B_new
        # a child worse than the kept half's worst cannot survive the next sort: its DTW may stop early
        threshold = float(fit[half - 1]) if settings.early_abandon else np.inf
        fit[half:] = batch_fitness(ref, dev, np.ascontiguousarray(A[half:]), np.ascontiguousarray(B[half:]), band, threshold)
        if progress is not None:
            progress(g + 2, total)
    best = int(np.argmin(fit))
    a, b = A[best], B[best]
    history.append(fit[best])
    path, _ = band_path(ref, np.ascontiguousarray(rot.multiply(rot.multiply(a, dev), b)), band)
    t_path_ref = t_ref[path[:, 0]]
    t_path_dev = t_ref[path[:, 1]] - offset0  # the device time of the matched device sample
    # the clock the warp implies: a line through the matched times, weighted by the squared rate
    # (where the L-frame rests, every warp costs the same and the path wanders in the band)
    w_rate = np.linalg.norm(rot.angular_rate(t_ref, ref), axis=1)[path[:, 0]]
    (slope, intercept), clock_cov = np.polyfit(t_path_dev, t_path_ref, 1, w=w_rate, cov=True)  # polyfit squares the weights
    moving = w_rate > np.radians(10.0)  # at rest the path may wander anywhere in the band at no cost
    edge = (np.abs(path[:, 0] - path[:, 1]) >= band) & moving
    spread, axis = rotation_axis_spread(reference)
    flags = []
    if edge.any():
        flags.append(f"band_edge: {edge.mean():.1%} of the warp path lies on the band edge (+-{settings.band_s} s) while moving: "
                     "widen the band (GaDtwSettings.band_s)")
    if spread < FastSettings().single_axis_spread:
        flags.append("single_axis: the rotation about the motion's axis is split arbitrarily between q_world and q_body")
    n_eval = P + settings.generations * (P - half)
    sig_world, sig_body = _laplace_sigmas(ref, dev, a, b, band) if spread >= FastSettings().single_axis_spread else (np.nan, np.nan)
    alignment = Alignment(
        a if a[0] >= 0 else -a,
        b if b[0] >= 0 else -b,
        float(intercept),
        float((slope - 1.0) * 1e6),
        "ga-dtw",
        uncertainty={
            "offset_s": float(np.sqrt(clock_cov[1, 1])),
            "drift_ppm": float(np.sqrt(clock_cov[0, 0]) * 1e6),
            "world_deg": sig_world,
            "body_deg": sig_body,
        },
        diagnostics={
            "observable": spread >= FastSettings().single_axis_spread,
            "fitness": float(fit[best]),
            "evaluations": n_eval,
            "band_samples": band,
            "band_edge_fraction": float(edge.mean()),
            "gross_offset_s": float(offset0),
            "peak_correlation": peak,
            "n_samples": int(len(ref)),
            "reference_stride": stride,
            "fitness_rate_hz": float(rate),
        },
        flags=tuple(flags),
        runtime_s=time.perf_counter() - start,
        curves={"rate_correlation": coarse.curve()},
    )
    return GaDtwResult(alignment, t_path_ref, t_path_dev, np.array(history))


def _fit(request: AlignRequest) -> Fit:
    """GA+DTW on one device, its progress reported per generation; the fit's details are the whole result (the warp path)."""
    report = request.options.progress
    result = align_ga_dtw(request.reference, request.device, settings_of(request, GaDtwSettings),
                          progress=None if report is None else (lambda done, total: report(request.name, done, total)))
    return Fit(result.alignment, result)


#: GA+DTW in :data:`imubench.sync.methods.METHODS`.
METHOD = AlignMethod("ga-dtw", "the paper's GA+DTW (500 x 200; a progress bar shows its ETA)", _fit, fits_part=True, fitted=True, centred=True,
                     settings_type=GaDtwSettings)
