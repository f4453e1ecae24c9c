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
    Masks are not carried over (they belong to the source's samples).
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
        idx = np.clip(np.searchsorted(t_src, t_new, side="right") - 1, 0, len(t_src) - 2)
        lo, hi = t_src[idx], t_src[idx + 1]
        frac = np.clip((t_new - lo) / (hi - lo), 0.0, 1.0)
        span_ok = np.ones(len(t_new), dtype=bool)
        if max_interval_s is not None:
            if not max_interval_s > 0:
                raise ImubenchError(f"max_interval_s must be positive, got {max_interval_s}")
            span_ok &= (hi - lo) <= max_interval_s
        if len(source.gap_t_s):
            # a gap strictly inside (lo, hi) forbids interpolation over that interval
            first_after_lo = np.searchsorted(source.gap_t_s, lo, side="right")
            first_at_hi = np.searchsorted(source.gap_t_s, hi, side="left")
            span_ok &= first_at_hi <= first_after_lo
        exact = frac == 0.0
        span_ok |= exact & inside  # a requested time equal to a source sample needs no interpolation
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
