"""SLERP resampling of an attitude series onto another time base."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core.errors import ImubenchError
from imubench.core.rotations import conjugate, from_rotvec, multiply, to_rotvec
from imubench.core.series import AttitudeSeries, check_timestamps


@dataclass(frozen=True)
class Resampled:
    """Result of :func:`slerp`.

    Attributes:
        series: the resampled attitude, on the requested timestamps that could be filled.
        keep: boolean mask over the requested timestamps: which ones are in ``series``.
        n_outside: requested samples outside the source's time span (never extrapolated).
        n_in_gaps: requested samples inside a source interval that holds a recorded gap or
            is longer than ``max_interval_s`` (never interpolated across).
    """

    series: AttitudeSeries
    keep: NDArray[np.bool_]
    n_outside: int
    n_in_gaps: int


def slerp(source: AttitudeSeries, t_s: ArrayLike, *, max_interval_s: float | None = None) -> Resampled:
    """Resample ``source`` (``q_parent_child``, same frames out) onto timestamps ``t_s``.

    Spherical linear interpolation between the two source samples that bracket each
    requested time; the source timestamps may be irregular. Requested times outside
    ``[source.t_s[0], source.t_s[-1]]`` are dropped (no extrapolation), and so are those
    whose bracketing interval contains one of ``source.gap_t_s`` or is longer than
    ``max_interval_s``; both are counted. ``t_s`` must be on the same clock as ``source``.
    Masks and a stated covariance are not carried over (they belong to the source's samples;
    :func:`imubench.pipeline.score.nees_at` interpolates the covariance where it is scored).
    """
    t_new = check_timestamps(t_s, "requested timestamps", min_samples=1)
    t_src = source.t_s
    inside = (t_new >= t_src[0]) & (t_new <= t_src[-1])
    n_outside = int((~inside).sum())
    if len(t_src) == 1:
        idx = np.zeros(len(t_new), dtype=int)
        frac = np.zeros(len(t_new))
        span_ok = np.ones(len(t_new), dtype=bool)
        q0 = q1 = source.q_wxyz[idx]
    else:
        idx, frac = bracket(t_src, t_new)
        span_ok = _span_ok(source, idx, max_interval_s)
        span_ok |= (frac == 0.0) & inside  # a requested time equal to a source sample needs no interpolation
        q0 = source.q_wxyz[idx]
        q1 = source.q_wxyz[idx + 1]
    keep = inside & span_ok
    n_in_gaps = int((inside & ~span_ok).sum())
    if not keep.any():
        raise ImubenchError(
            f"no requested timestamp falls inside the series' time span [{t_src[0]:.6g}, {t_src[-1]:.6g}] s"
            f" outside its gaps: the streams do not overlap in time",
            source=source.source,
        )
    rel = to_rotvec(multiply(conjugate(q0[keep]), q1[keep]))
    q = multiply(q0[keep], from_rotvec(rel * frac[keep, None]))
    out = AttitudeSeries(
        t_new[keep], q, source.parent, source.child, source=source.source, clock=source.clock, gap_t_s=source.gap_t_s
    )
    return Resampled(out, keep, n_outside, n_in_gaps)


def slerp_or_nan(series: AttitudeSeries, t: ArrayLike, max_interval_s: float) -> NDArray[np.float64]:
    """``series`` (its ``q_parent_child``) at the (sorted, possibly repeated) times ``t`` (seconds); NaN rows where it
    is not known (outside it, in a gap, across an interval over ``max_interval_s``)."""
    uniq, inverse = np.unique(t, return_inverse=True)
    out = np.full((len(uniq), 4), np.nan)
    inside = (uniq >= series.t_s[0]) & (uniq <= series.t_s[-1])
    if inside.any():
        res = slerp(series, uniq[inside], max_interval_s=max_interval_s)
        known = np.flatnonzero(inside)[res.keep]
        out[known] = res.series.q_wxyz
    return out[inverse]


def known_at(source: AttitudeSeries, t_s: ArrayLike, *, max_interval_s: float | None = None) -> NDArray[np.bool_]:
    """Which of the times ``t_s`` (sorted, same clock as ``source``) :func:`slerp` would fill: ``slerp(...).keep``
    without interpolating anything, so a caller can pick the samples it needs first."""
    t_new = np.asarray(t_s, dtype=float)
    t_src = source.t_s
    inside = (t_new >= t_src[0]) & (t_new <= t_src[-1])
    if len(t_src) == 1:
        return inside
    idx, frac = bracket(t_src, t_new)
    return inside & (_span_ok(source, idx, max_interval_s) | (frac == 0.0))


def positions_at(reference: AttitudeSeries, tau: ArrayLike) -> NDArray[np.float64] | None:
    """The reference body's positions (metres, reference world) at reference times ``tau`` (seconds), linear between
    known ones, NaN outside them; None when the reference has none (or fewer than 10 known)."""
    pos = reference.positions_m
    if pos is None:
        return None
    known = np.isfinite(pos).all(axis=1)
    if known.sum() < 10:
        return None
    t = reference.t_s[known]
    return np.column_stack([np.interp(tau, t, pos[known, k], left=np.nan, right=np.nan) for k in range(3)])


def bracket(t_src: NDArray[np.float64], t_new: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """The source interval ``[t_src[i], t_src[i + 1]]`` that brackets each requested time, and the fraction of it."""
    idx = np.clip(np.searchsorted(t_src, t_new, side="right") - 1, 0, len(t_src) - 2)
    lo, hi = t_src[idx], t_src[idx + 1]
    return idx, np.clip((t_new - lo) / (hi - lo), 0.0, 1.0)


def _span_ok(source: AttitudeSeries, idx: NDArray[np.intp], max_interval_s: float | None) -> NDArray[np.bool_]:
    """Per source interval ``[t_s[i], t_s[i + 1]]`` of ``idx``: may it be interpolated across (it holds no
    recorded gap strictly inside, and is no longer than ``max_interval_s``)."""
    lo, hi = source.t_s[idx], source.t_s[idx + 1]
    ok = np.ones(len(lo), dtype=bool)
    if max_interval_s is not None:
        if not max_interval_s > 0:
            raise ImubenchError(f"max_interval_s must be positive, got {max_interval_s}")
        ok &= (hi - lo) <= max_interval_s
    if len(source.gap_t_s):
        # a gap strictly inside (lo, hi) forbids interpolation over that interval
        ok &= np.searchsorted(source.gap_t_s, hi, side="left") <= np.searchsorted(source.gap_t_s, lo, side="right")
    return ok


class Interpolant:
    """``source`` (``q_parent_child``) prepared for SLERP at many sets of times, as a fit does at every
    iteration: each source interval's rotation is computed once, where :func:`slerp` computes it per
    requested time. The values of :func:`slerp` (the same operations, without the series' renormalisation), with the
    body angular rate (child frame, rad/s) that SLERP moves at, which is the attitude's derivative:
    ``d q / d t = q [0, rate / 2]``."""

    def __init__(self, source: AttitudeSeries, max_interval_s: float | None = None):
        if len(source) < 2:
            raise ImubenchError("an attitude series needs at least 2 samples to interpolate", source=source.source)
        self.source = source
        q = source.q_wxyz
        self._rel = to_rotvec(multiply(conjugate(q[:-1]), q[1:]))  # each interval's rotation, child frame
        self._rate = self._rel / np.diff(source.t_s)[:, None]
        self._ok = _span_ok(source, np.arange(len(source) - 1), max_interval_s)

    def at(self, t_s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
        """At the times ``t_s`` (any order, same clock as the source): the attitude (N, 4), where it is known
        (inside the source's span, not across a gap or a too-long interval: :func:`slerp`'s rule), and the
        body rate (N, 3). Unknown rows hold the identity and a zero rate."""
        t = np.asarray(t_s, dtype=float)
        src = self.source.t_s
        idx, frac = bracket(src, t)
        known = (t >= src[0]) & (t <= src[-1]) & (self._ok[idx] | (frac == 0.0))
        q = multiply(self.source.q_wxyz[idx], from_rotvec(self._rel[idx] * frac[:, None]))
        rate = self._rate[idx]
        if not known.all():
            q[~known] = (1.0, 0.0, 0.0, 0.0)
            rate[~known] = 0.0
        return q, known, rate
