"""Attitude error metrics (pure numpy).

Two families, both computed from a reference ``q_ref = q_ab`` and a device estimate
``q_dev`` of the same rotation (same parent frame a, same child frame b, same samples):

**The paper's RMS roll, pitch and yaw errors** (Tables III-VI). Each attitude is turned
into intrinsic ZYX Euler angles (:func:`imubench.core.rotations.to_euler_zyx`), the
device's angles minus the reference's are wrapped into [-180, 180) deg, and the RMS is
taken per angle. This is what comparing Euler plots means, and what the paper reports;
it is undefined at +-90 deg pitch, where yaw and roll of either attitude jump, so a
trial that passes near it inflates the roll and yaw errors (use the quaternion metrics
below there).

**The BROAD metrics** (Laidig et al., Data 6(7):72, 2021). The earth-frame error
quaternion ``q_err = q_dev * conj(q_ref)``:

* total error = rotation angle of ``q_err`` = ``2 acos(|w|)``, in [0, 180] deg;
* heading error = ``2 atan(|z / w|)``: the part of ``q_err`` about the vertical z axis of
  frame a, in [0, 180] deg;
* inclination error = ``2 acos(sqrt(w^2 + z^2))``: the tilt part, in [0, 180] deg.

All are invariant under ``q -> -q`` of either input:

>>> import numpy as np
>>> q = np.array([[np.cos(0.05), 0.0, 0.0, np.sin(0.05)]])  # 5.73 deg about z
>>> e = broad_errors_rad(q, np.array([[1.0, 0, 0, 0]]))
>>> np.round(np.degrees([e.total[0], e.heading[0], e.inclination[0]]), 3).tolist()
[5.73, 5.73, 0.0]
>>> e2 = broad_errors_rad(-q, np.array([[-1.0, 0, 0, 0]]))
>>> bool(np.allclose(e.total, e2.total))
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core.errors import ImubenchError
from imubench.core.intervals import t_half_width
from imubench.core.rotations import conjugate, multiply, to_euler_zyx, to_rotvec
from imubench.measures.over_time import (
    DEFAULT_WINDOWS,
    REST_RATE_RAD_S,
    Drift,
    Settling,
    Thresholds,
    heading_drift,
    in_motion,
    relative_errors_deg,
    window_pairs,
)

FloatArray = NDArray[np.float64]


def wrap_deg(angle_deg: ArrayLike) -> FloatArray:
    """Wrap angles in degrees into [-180, 180)."""
    return (np.asarray(angle_deg, dtype=float) + 180.0) % 360.0 - 180.0


def rms(values: ArrayLike) -> float:
    """Root mean square of a vector (NaN if empty)."""
    v = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(v**2))) if v.size else float("nan")


def euler_errors_deg(q_ref: ArrayLike, q_dev: ArrayLike) -> FloatArray:
    """Per-sample Euler errors ``[roll, pitch, yaw]`` in degrees, device minus reference.

    Both inputs are ``q_ab`` for the same frames a <- b, shape (T, 4). The angles are the
    intrinsic ZYX (yaw, pitch, roll) of each, the differences wrapped into [-180, 180).
    """
    e_ref = to_euler_zyx(q_ref, degrees=True)
    e_dev = to_euler_zyx(q_dev, degrees=True)
    ypr = wrap_deg(e_dev - e_ref)
    return ypr[:, ::-1]


@dataclass(frozen=True)
class BroadErrors:
    """Per-sample BROAD errors in radians, each shape (T,)."""

    total: FloatArray
    heading: FloatArray
    inclination: FloatArray


def broad_errors_rad(q_ref: ArrayLike, q_dev: ArrayLike) -> BroadErrors:
    """BROAD total, heading and inclination errors (radians) of ``q_dev`` against ``q_ref``.

    Both are ``q_ab`` (frame b into frame a, whose z axis is vertical), shape (T, 4); the
    earth-frame error quaternion is ``q_dev * conj(q_ref)``.
    """
    q_err = multiply(q_dev, conjugate(q_ref))
    w = np.abs(q_err[:, 0])
    z = np.abs(q_err[:, 3])
    xy = np.hypot(q_err[:, 1], q_err[:, 2])
    # the BROAD formulas, written with atan2: identical for unit q_err, but accurate near 0
    # where acos loses half the digits (2 acos(|w|) = 2 atan2(|v|, |w|), and
    # 2 acos(sqrt(w^2 + z^2)) = 2 atan2(sqrt(x^2 + y^2), sqrt(w^2 + z^2)))
    total = 2.0 * np.arctan2(np.hypot(xy, z), w)
    heading = 2.0 * np.arctan2(z, w)  # = 2 atan(|z/w|), defined at w = 0 too
    inclination = 2.0 * np.arctan2(xy, np.hypot(w, z))
    return BroadErrors(total, heading, inclination)


@dataclass(frozen=True)
class ErrorStats:
    """Summary statistics of one per-sample error angle over the scored samples, degrees: evo's (``rmse``,
    ``mean``, ``median``, ``std`` with ``ddof=0``, ``min``, ``max``, ``sse`` the sum of squares, deg^2) and the
    95th percentile."""

    rmse: float
    mean: float
    std: float
    median: float
    p95: float
    min: float
    max: float
    sse: float

    @classmethod
    def of(cls, values_deg: ArrayLike) -> ErrorStats:
        v = np.asarray(values_deg, dtype=float)
        if not v.size:
            return cls(*(float("nan"),) * 8)
        return cls(rms(v), float(v.mean()), float(v.std()), float(np.median(v)), float(np.percentile(v, 95)), float(v.min()),
                   float(v.max()), float(np.dot(v, v)))

    def as_dict(self) -> dict[str, float]:
        return {"rmse": self.rmse, "mean": self.mean, "std": self.std, "median": self.median, "p95": self.p95, "min": self.min,
                "max": self.max, "sse": self.sse}


@dataclass(frozen=True)
class RelativeErrors:
    """The relative orientation error over one window (:mod:`imubench.measures.over_time`): the window (``"1s"``,
    ``"100f"``), how many sample pairs, and the statistics of their errors (degrees)."""

    window: str
    n_pairs: int
    stats: ErrorStats

    def as_dict(self) -> dict[str, object]:
        return {"n_pairs": self.n_pairs, **self.stats.as_dict()}


#: A 3-DOF NEES sample's two-sided 95 % bounds under a consistent estimator (chi-square, 3 degrees of freedom).
NEES_BOUNDS_95 = (0.2158, 9.3484)


@dataclass(frozen=True)
class Consistency:
    """Is an estimator's stated attitude covariance consistent with its error? (:func:`consistency`)

    Attributes:
        mean_nees: the time average of the NEES; 3 (the degrees of freedom) for a consistent estimator.
        ci: its ``level`` interval (on the log of a moving-block bootstrap's draws, ten blocks; NaN with fewer
            than five).
        level: the interval's nominal coverage.
        fraction_outside: the share of samples whose NEES is outside :data:`NEES_BOUNDS_95` (0.05 if consistent).
        verdict: ``"consistent"`` (the interval holds 3), ``"overconfident"`` (it is above 3: the error is larger
            than the covariance says), ``"conservative"`` (below 3), or ``"undecided"`` (no interval).
        n_samples: the samples it is over.
    """

    mean_nees: float
    ci: tuple[float, float]
    level: float
    fraction_outside: float
    verdict: str
    n_samples: int

    def as_dict(self) -> dict[str, object]:
        return {"mean_nees": self.mean_nees, "dof": 3, "ci": list(self.ci), "level": self.level,
                "fraction_outside_95": self.fraction_outside, "verdict": self.verdict, "n_samples": self.n_samples}


def nees(q_ref: ArrayLike, q_dev: ArrayLike, cov_rad2: ArrayLike) -> FloatArray:
    """The normalised estimation error squared of each sample, ``d^T P^-1 d`` (:func:`consistency` reads them).

    ``q_ref`` and ``q_dev`` are ``q_ab`` of the same frames (T, 4); ``d`` is the rotation vector of
    ``q_ref^-1 * q_dev`` (the device's error in frame-b coordinates, rad) and ``cov_rad2`` the device's stated
    covariance of it (T, 3, 3), in the same coordinates (:attr:`imubench.core.series.AttitudeSeries.cov_rad2`).

    >>> q = np.tile([1.0, 0.0, 0.0, 0.0], (4, 1))
    >>> d = np.array([[np.cos(0.005), np.sin(0.005), 0.0, 0.0]] * 4)   # 0.01 rad about x
    >>> np.round(nees(q, d, np.tile(np.eye(3) * 1e-4, (4, 1, 1))), 6).tolist()
    [1.0, 1.0, 1.0, 1.0]
    """
    ref, dev = np.asarray(q_ref, dtype=float), np.asarray(q_dev, dtype=float)
    cov = np.asarray(cov_rad2, dtype=float)
    if ref.shape != dev.shape or ref.ndim != 2 or ref.shape[1] != 4 or cov.shape != (len(ref), 3, 3):
        raise ImubenchError(f"expected two (T, 4) quaternion arrays and (T, 3, 3) covariances, got {ref.shape}, {dev.shape} and {cov.shape}")
    return quadratic_form(to_rotvec(multiply(conjugate(ref), dev)), symmetric_entries(cov))


#: The entries of a symmetric 3 x 3 matrix that :func:`quadratic_form` reads: (0,0), (0,1), (0,2), (1,1), (1,2), (2,2).
SYMMETRIC = ((0, 0, 0, 1, 1, 2), (0, 1, 2, 1, 2, 2))


def symmetric_entries(cov: ArrayLike) -> FloatArray:
    """The six distinct entries (:data:`SYMMETRIC`) of symmetric 3 x 3 matrices (T, 3, 3), as (T, 6)."""
    c = np.asarray(cov)
    return np.asarray(c[:, SYMMETRIC[0], SYMMETRIC[1]], dtype=float)  # picked, then widened: no (T, 3, 3) copy in float64


def quadratic_form(d: ArrayLike, entries: ArrayLike) -> FloatArray:
    """``d^T P^-1 d`` for each row of ``d`` (T, 3) and positive definite ``P`` given by its six entries (T, 6,
    :func:`symmetric_entries`): the adjugate over the determinant, ten times faster than a batched solve; a ``P``
    that is not positive definite (its determinant not above 0) is an error.

    >>> float(quadratic_form([[1.0, 2.0, 0.0]], [[2.0, 0.0, 0.0, 4.0, 0.0, 1.0]])[0])  # 1/2 + 4/4
    1.5
    """
    x, y, z = np.asarray(d, dtype=float).T
    a, b, c, e, f, g = np.asarray(entries, dtype=float).T  # [[a, b, c], [b, e, f], [c, f, g]]
    ag, ab, ac = e * g - f * f, c * f - b * g, b * f - c * e  # the adjugate's first row ...
    det = a * ag + b * ab + c * ac
    if not np.all(det > 0):
        k = int(np.argmin(det > 0))
        raise ImubenchError(f"a stated attitude covariance is not positive definite (determinant {det[k]:.3g}): no NEES", sample=k)
    quad = x * x * ag + y * y * (a * g - c * c) + z * z * (a * e - b * b) + 2.0 * (x * y * ab + x * z * ac + y * z * (b * c - a * f))
    return quad / det


def consistency(nees_values: ArrayLike, *, block: int | None = None, n_boot: int = 1000, level: float = 0.95,
                seed: int = 0) -> Consistency:
    """Is a stated covariance consistent with the error? From the per-sample NEES (:func:`nees`, navlie's test):
    their mean, 3 if it is. The mean's interval is a t interval on the log of a moving-block bootstrap's draws (their
    standard error, as :func:`paired_rms_difference`; on the log, so that it stays positive and follows the skew of a
    chi-square's mean), with blocks of ``block`` samples (a tenth of them by default).

    Against a reference with a fitted alignment the fit has absorbed the mean error, so the NEES is lower than
    the estimator's own.

    >>> consistency(np.full(100, 3.0)).verdict
    'consistent'
    """
    values = np.asarray(nees_values, dtype=float)
    n = len(values)
    nan = float("nan")
    block = max(1, n // 10) if block is None else max(1, min(int(block), n))
    mean = float(values.mean()) if n else nan
    ci = (nan, nan)
    m = int(np.ceil(n / block)) if n else 0
    if m >= 5 and mean > 0:
        draws = _block_rms_draws(np.sqrt(np.maximum(values, 0.0)), block=block, n_boot=n_boot, seed=seed)[:, 0] ** 2  # mean = rms(sqrt)^2
        half = t_half_width(np.log(np.maximum(draws, 1e-300)), m, level)
        ci = (mean * float(np.exp(-half)), mean * float(np.exp(half)))
    if np.isnan(ci[0]):
        verdict = "undecided"
    else:
        verdict = "overconfident" if ci[0] > 3.0 else "conservative" if ci[1] < 3.0 else "consistent"
    outside = float(np.mean((values < NEES_BOUNDS_95[0]) | (values > NEES_BOUNDS_95[1]))) if n else nan
    return Consistency(mean, ci, level, outside, verdict, n)


@dataclass(frozen=True)
class AttitudeErrors:
    """Summary of an attitude comparison over the selected samples.

    Attributes:
        rms_roll_deg, rms_pitch_deg, rms_yaw_deg: the paper's RMS Euler errors, degrees.
        total_rmse_deg, heading_rmse_deg, inclination_rmse_deg: BROAD RMSE, degrees.
        n_samples: how many samples the RMS values are over.
        total_stats, heading_stats, inclination_stats: rmse, mean, std, median, p95, min, max and sse of
            the per-sample total, heading and inclination errors (:class:`ErrorStats`), degrees.
        relative: the relative orientation errors over each window (:class:`RelativeErrors`), where the
            samples' times were given.
        heading_drift: the heading error's drift rate (:class:`imubench.measures.over_time.Drift`), likewise.
        at_rest, moving: the total error's statistics over the samples at rest and in motion
            (:func:`imubench.measures.over_time.in_motion`: the reference's rate below or above 0.1 rad/s), likewise.
        settling: the total error's convergence time and recoveries (:func:`imubench.measures.over_time.settling`), likewise.
        consistency: the NEES of the estimator's stated attitude covariance (:func:`nees`), where it states one.
    """

    rms_roll_deg: float
    rms_pitch_deg: float
    rms_yaw_deg: float
    total_rmse_deg: float
    heading_rmse_deg: float
    inclination_rmse_deg: float
    n_samples: int
    total_stats: ErrorStats | None = None
    heading_stats: ErrorStats | None = None
    inclination_stats: ErrorStats | None = None
    relative: tuple[RelativeErrors, ...] = ()
    heading_drift: Drift | None = None
    at_rest: tuple[int, ErrorStats] | None = None
    moving: tuple[int, ErrorStats] | None = None
    settling: Settling | None = None
    consistency: Consistency | None = None
    rest_rad_s: float = REST_RATE_RAD_S

    def as_dict(self) -> dict[str, object]:
        """The JSON result fields of one device (see docs/results.md)."""
        out: dict[str, object] = {
            "rms_deg": {"roll": self.rms_roll_deg, "pitch": self.rms_pitch_deg, "yaw": self.rms_yaw_deg},
            "total_rmse_deg": self.total_rmse_deg,
            "heading_rmse_deg": self.heading_rmse_deg,
            "inclination_rmse_deg": self.inclination_rmse_deg,
            "n_samples": self.n_samples,
        }
        if self.total_stats is not None:
            out["stats_deg"] = {name: s.as_dict() for name, s in (("total", self.total_stats), ("heading", self.heading_stats),
                                                                    ("inclination", self.inclination_stats)) if s is not None}
        if self.relative:
            out["relative_deg"] = {r.window: r.as_dict() for r in self.relative}
        if self.heading_drift is not None:
            out["heading_drift"] = self.heading_drift.as_dict()
        if self.at_rest is not None and self.moving is not None:
            out["by_motion"] = {"threshold_rad_s": self.rest_rad_s,
                                **{name: {"n_samples": n, **st.as_dict()} for name, (n, st) in (("at_rest", self.at_rest), ("moving", self.moving))}}
        if self.settling is not None:
            out["settling"] = self.settling.as_dict()
        if self.consistency is not None:
            out["consistency"] = self.consistency.as_dict()
        return out


def attitude_errors(q_ref: ArrayLike, q_dev: ArrayLike, mask: ArrayLike | None = None, *, t_s: ArrayLike | None = None,
                    windows: tuple[str, ...] = DEFAULT_WINDOWS, moving: ArrayLike | None = None,
                    nees_values: ArrayLike | None = None, thresholds: Thresholds = Thresholds()) -> AttitudeErrors:
    """Both metric families over the samples where ``mask`` is true (all if ``None``); with the samples'
    times ``t_s`` (seconds), also the relative errors over ``windows``, the heading's drift rate and the
    errors at rest and in motion (:mod:`imubench.measures.over_time`; ``moving`` says which samples move, else
    :func:`~imubench.measures.over_time.in_motion` of these samples); with the per-sample NEES of the device's stated
    covariance (``nees_values``, (T,): :func:`nees`), its :func:`consistency`. ``thresholds``: the levels the settling
    and the rest / motion split decide by (:class:`~imubench.measures.over_time.Thresholds`).

    ``q_ref`` and ``q_dev`` are ``q_ab`` for the same frames and the same sample times,
    shape (T, 4).
    """
    ref = np.asarray(q_ref, dtype=float)
    dev = np.asarray(q_dev, dtype=float)
    if ref.shape != dev.shape or ref.ndim != 2 or ref.shape[1] != 4:
        raise ImubenchError(f"expected two (T, 4) quaternion arrays of the same shape, got {ref.shape} and {dev.shape}")
    sel = np.ones(len(ref), dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    if sel.shape != (len(ref),):
        raise ImubenchError(f"expected a mask of shape ({len(ref)},), got {sel.shape}")
    if not sel.any():
        raise ImubenchError("the mask selects no sample to score")
    ref, dev = ref[sel], dev[sel]
    eul = euler_errors_deg(ref, dev)
    broad = broad_errors_rad(ref, dev)
    total_deg = np.degrees(broad.total)
    relative: tuple[RelativeErrors, ...] = ()
    drift = None
    split: dict[str, tuple[int, ErrorStats] | None] = {"rest": None, "moving": None}
    settled = None
    if t_s is not None:
        t = np.asarray(t_s, dtype=float)
        if t.shape != (len(sel),):
            raise ImubenchError(f"expected {len(sel)} sample times, got shape {t.shape}")
        t = t[sel]
        relative = tuple(RelativeErrors(w, len(i), ErrorStats.of(relative_errors_deg(ref, dev, i, j)))
                         for w in windows for i, j in (window_pairs(t, w),))
        drift = heading_drift(t, ref, dev)
        motion = in_motion(t, ref, threshold_rad_s=thresholds.rest_rad_s) if moving is None else np.asarray(moving, dtype=bool)[sel]
        split = {k: (int(m.sum()), ErrorStats.of(total_deg[m])) for k, m in (("rest", ~motion), ("moving", motion))}
        settled = thresholds.settling(t, total_deg)
    consistent = None
    if nees_values is not None:
        values = np.asarray(nees_values, dtype=float)
        if values.shape != (len(sel),):
            raise ImubenchError(f"expected {len(sel)} NEES values, got shape {values.shape}")
        consistent = consistency(values[sel])
    return AttitudeErrors(
        rms_roll_deg=rms(eul[:, 0]),
        rms_pitch_deg=rms(eul[:, 1]),
        rms_yaw_deg=rms(eul[:, 2]),
        total_rmse_deg=float(np.degrees(rms(broad.total))),
        heading_rmse_deg=float(np.degrees(rms(broad.heading))),
        inclination_rmse_deg=float(np.degrees(rms(broad.inclination))),
        n_samples=int(sel.sum()),
        total_stats=ErrorStats.of(total_deg),
        heading_stats=ErrorStats.of(np.degrees(broad.heading)),
        inclination_stats=ErrorStats.of(np.degrees(broad.inclination)),
        relative=relative,
        heading_drift=drift,
        at_rest=split["rest"],
        moving=split["moving"],
        settling=settled,
        consistency=consistent,
        rest_rad_s=thresholds.rest_rad_s,
    )


def _block_rms_draws(errors: ArrayLike, *, block: int, n_boot: int, seed: int) -> FloatArray:
    """The moving-block bootstrap's draws of the RMS of each column of ``errors`` (T, k) or (A, T, k), (n_boot, k):
    every column of a draw takes the same blocks (and the same alternative), so columns stay paired."""
    e = np.asarray(errors, dtype=float)
    e = e[:, None] if e.ndim == 1 else e
    e = e[None] if e.ndim == 2 else e  # (A, T, k)
    n = e.shape[1]
    block = max(1, min(int(block), n))
    n_blocks = int(np.ceil(n / block))
    rng = np.random.default_rng(seed)
    sq = np.concatenate([e**2, e[:, : block - 1] ** 2], axis=1)  # wrap around so every start has a full block
    csum = np.concatenate([np.zeros((e.shape[0], 1, e.shape[2])), np.cumsum(sq, axis=1)], axis=1)
    starts = rng.integers(0, n, (n_boot, n_blocks))
    alt = rng.integers(0, e.shape[0], (n_boot, 1)) if e.shape[0] > 1 else np.zeros((n_boot, 1), dtype=int)
    block_sums = csum[alt, starts + block] - csum[alt, starts]  # (n_boot, n_blocks, k)
    return np.sqrt(block_sums.sum(axis=1) / (n_blocks * block))


def bootstrap_rms_ci(
    errors: ArrayLike, *, block: int, n_boot: int = 1000, level: float = 0.95, seed: int = 0
) -> tuple[FloatArray, FloatArray]:
    """Percentile confidence interval of the RMS of each column of ``errors`` (T, k), by a moving-block bootstrap.

    Errors of an attitude estimate are correlated in time, so whole blocks of ``block``
    consecutive samples are resampled (with replacement) rather than single samples.
    ``errors`` may also be a stack (A, T, k) of the same samples' errors under A alternatives
    (e.g. alignments drawn from their uncertainty): each bootstrap draw then takes one
    alternative at random, so the interval holds that uncertainty too.

    >>> lo, hi = bootstrap_rms_ci(np.ones((100, 1)), block=10)
    >>> float(lo[0]), float(hi[0])
    (1.0, 1.0)
    """
    rms_boot = _block_rms_draws(errors, block=block, n_boot=n_boot, seed=seed)
    alpha = (1.0 - level) / 2.0
    return np.quantile(rms_boot, alpha, axis=0), np.quantile(rms_boot, 1.0 - alpha, axis=0)


def debiased_rms_ci(
    errors: ArrayLike, base: ArrayLike, *, block: int, n_boot: int = 1000, level: float = 0.95, seed: int = 0
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The RMS of each column of ``base`` (T, k: the errors under the stated alignment) corrected for the bias that an
    uncertain alignment adds, and its basic-bootstrap interval: ``(estimate, low, high)``, each (k,), all at least 0.

    ``errors`` (A, T, k) holds the same samples' errors under A alignments drawn from the alignment's uncertainty (as
    :func:`bootstrap_rms_ci`'s stack). An alignment off by a random rotation raises an RMS on average (the rotation adds
    to every error in quadrature), so the scored RMS sits above the true one by about what the draws sit above it: the
    draws' percentile interval can lie wholly above the scored value and miss the truth below it. Reflected about the
    scored RMS ``r``, the estimate is ``2 r - median(draws)`` and the interval ``[2 r - q_hi, 2 r - q_lo]`` (the basic
    bootstrap): the estimate is the interval's centre (its median), and the interval holds it by construction.

    >>> e = np.ones((100, 1))
    >>> est, lo, hi = debiased_rms_ci(np.stack([e, e]), e, block=10)
    >>> float(est[0]), float(lo[0]), float(hi[0])
    (1.0, 1.0, 1.0)
    """
    b = np.asarray(base, dtype=float)
    b = b[:, None] if b.ndim == 1 else b
    draws = _block_rms_draws(errors, block=block, n_boot=n_boot, seed=seed)
    alpha = (1.0 - level) / 2.0
    scored = np.sqrt(np.mean(b**2, axis=0))
    q_lo, q_mid, q_hi = (np.quantile(draws, q, axis=0) for q in (alpha, 0.5, 1.0 - alpha))
    return np.maximum(2 * scored - q_mid, 0.0), np.maximum(2 * scored - q_hi, 0.0), np.maximum(2 * scored - q_lo, 0.0)


@dataclass(frozen=True)
class PairedDifference:
    """Run B's RMS error minus run A's over the same samples, with a paired moving-block bootstrap interval, and
    what it says (:func:`paired_rms_difference`).

    Attributes:
        difference_deg: RMS(B) - RMS(A), degrees (positive: A has the smaller error).
        ci_deg: its ``level`` interval.
        verdict: ``"A better"``, ``"B better"``, ``"no difference"`` (the interval inside +-``margin_deg``) or
            ``"undecided"`` (the interval holds 0 and reaches beyond the margin: more data would tell).
        n_samples, block: the common samples and the bootstrap's block (samples).
    """

    difference_deg: float
    ci_deg: tuple[float, float]
    level: float
    margin_deg: float
    verdict: str
    n_samples: int
    block: int

    def as_dict(self) -> dict[str, object]:
        return {"difference_deg": self.difference_deg, "ci_deg": list(self.ci_deg), "level": self.level,
                "margin_deg": self.margin_deg, "verdict": self.verdict, "n_samples": self.n_samples, "block": self.block}


def paired_block(t_s: ArrayLike) -> int:
    """The paired test's block (:func:`paired_rms_difference`), samples: a tenth of the samples at times ``t_s``
    (seconds; ten blocks), and at least one second of them. Politis and White's block, from the errors' own correlation
    (:func:`imubench.core.intervals.optimal_block`), was measured against it on the virtual lab and held the level less
    often (bench/results/paired_power.md)."""
    t = np.asarray(t_s, dtype=float)
    rate = 1.0 / float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    return int(max(round(rate), len(t) // 10, 1))


def paired_rms_difference(a_deg: ArrayLike, b_deg: ArrayLike, *, block: int, margin_deg: float = 0.05, n_boot: int = 2000,
                          level: float = 0.95, seed: int = 0) -> PairedDifference:
    """Is run A's error smaller than run B's? ``a_deg`` and ``b_deg`` are their per-sample errors at the same
    samples (T,), degrees. Each bootstrap draw takes the same blocks of ``block`` consecutive samples from both
    (a paired moving-block bootstrap), so what the two share (the motion, the reference's noise) cancels; the
    interval is a t interval (``m - 1`` degrees of freedom for ``m`` blocks) on the draws' standard error.

    >>> d = paired_rms_difference(np.full(600, 1.0), np.full(600, 1.3), block=60)
    >>> round(d.difference_deg, 6), d.verdict
    (0.3, 'A better')
    """
    a, b = np.asarray(a_deg, dtype=float), np.asarray(b_deg, dtype=float)
    if a.shape != b.shape or a.ndim != 1 or not len(a):
        raise ImubenchError(f"expected two runs' errors at the same samples, got shapes {a.shape} and {b.shape}")
    block = max(1, min(int(block), len(a)))
    m = int(np.ceil(len(a) / block))
    draws = _block_rms_draws(np.column_stack([a, b]), block=block, n_boot=n_boot, seed=seed)
    half = t_half_width(draws[:, 1] - draws[:, 0], m, level)
    centre = rms(b) - rms(a)
    lo, hi = centre - half, centre + half
    if -margin_deg < lo and hi < margin_deg:
        verdict = "no difference"
    elif lo > 0:
        verdict = "A better"
    elif hi < 0:
        verdict = "B better"
    else:
        verdict = "undecided"
    return PairedDifference(centre, (lo, hi), level, margin_deg, verdict, len(a), block)
