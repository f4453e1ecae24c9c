"""Errors over time (pure numpy): relative orientation errors over windows, and the heading's drift rate.

**Relative orientation error** (a rotation-only analogue of evo's RPE, ``evo_rpe -r angle_deg``). For a
pair of scored samples ``(i, j)`` the reference's and the device's own motion between them are
``dq_ref = q_ref[i]* q_ref[j]`` and ``dq_dev = q_dev[i]* q_dev[j]`` (both in the body frame at ``i``), and
the error is the rotation angle of ``dq_ref* dq_dev``, degrees: how far the device's attitude moved
wrongly over the window, whatever its constant error. A constant ``q_world`` error cancels; a constant
``q_body`` error does not (it turns the motion's axis), as in evo.

The pairs are evo's (``filters.filter_pairs_by_index``): a window of ``N`` samples (``"Nf"``, evo's
RPE with a delta of N frames) takes the samples ``0, N, 2N, ...`` and pairs each with the next
(consecutive pairs, evo's default), or every ``(i, i + N)`` with ``all_pairs``. A window in seconds
(``"Ts"``) pairs each sample with the first one at least ``T`` seconds later, consecutively (each pair
starts where the last ended) or from every sample; a window that holds a hole in the samples (a gap, a
masked span: the pair's samples more than ``T`` plus 1.5 sample intervals apart) is left out. The samples are the scored ones: the reference's
stamps that the device covers, on the reference clock.

**Convergence and recovery** (:func:`settling`): the total error, as its moving RMS over half a second, is
*settled* where it stays at or under a threshold (2 deg by default) for at least ``hold_s`` (2 s; or to the
end of the recording). The convergence time is from the first sample given to the start of the first
settled stretch (0 when it starts settled; a score gives every sample the device's output covers, whatever its
mask, so that the convergence counts from the filter's first output); after it, each excursion (the error over the threshold) lasts
from the moment it leaves until the next settled stretch starts: its recovery time, or none when it has not
recovered by the end. Short dips under the threshold inside an excursion do not end it.

**Heading drift rate**: the least-squares slope of the signed heading error (the earth-frame error
rotation's part about the vertical, unwrapped) against time, in degrees per minute, with a
moving-block bootstrap interval (errors are correlated in time; :func:`drift_rate`). A filter without a magnetometer, or
one whose heading is wrong in a disturbed field, drifts; a constant heading error does not.

>>> import numpy as np
>>> t = np.arange(0.0, 60.0, 0.01)
>>> yaw = np.radians(0.5 * t / 60.0)  # a device whose heading drifts by 0.5 deg a minute
>>> q_ref = np.tile([1.0, 0, 0, 0], (len(t), 1))
>>> q_dev = np.column_stack([np.cos(yaw / 2), 0 * t, 0 * t, np.sin(yaw / 2)])
>>> round(heading_drift(t, q_ref, q_dev).rate_deg_per_min, 6)
0.5
>>> i, j = window_pairs(t, "100f")
>>> round(float(relative_errors_deg(q_ref, q_dev, i, j).max()), 6)  # 1 s of it: 0.5 / 60 deg
0.008333
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core.errors import ImubenchError
from imubench.core.intervals import t_half_width
from imubench.core.rotations import angle_between, conjugate, multiply

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: The windows a score reports by default: one second and ten seconds.
DEFAULT_WINDOWS = ("1s", "10s")

_WINDOW = re.compile(r"^\s*(\d+(?:\.\d*)?|\.\d+)\s*(f|s)\s*$")


def parse_window(spec: str) -> tuple[float, str]:
    """``"100f"`` (100 samples) or ``"2.5s"`` (seconds) as ``(100.0, "f")`` or ``(2.5, "s")``."""
    m = _WINDOW.match(str(spec))
    if not m:
        raise ImubenchError(f"expected a window as N f (samples, e.g. 100f) or T s (seconds, e.g. 1s), got {spec!r}")
    size, unit = float(m.group(1)), m.group(2)
    if size <= 0 or (unit == "f" and size != int(size)):
        raise ImubenchError(f"expected a positive window (a whole number of samples with f), got {spec!r}")
    return size, unit


def window_pairs(t_s: ArrayLike, window: str, *, all_pairs: bool = False) -> tuple[IntArray, IntArray]:
    """The sample pairs ``(i, j)`` of one window (``"Nf"`` or ``"Ts"``, :func:`parse_window`) over the scored
    samples at times ``t_s`` (seconds, increasing): evo's pair selection for samples, its analogue for
    seconds (module docstring). No pair: two empty arrays."""
    t = np.asarray(t_s, dtype=float)
    n = len(t)
    size, unit = parse_window(window)
    if unit == "f":
        delta = int(size)
        if all_pairs:
            i = np.arange(max(n - delta, 0))
            return i, i + delta
        ids = np.arange(0, n, delta)
        return ids[:-1], ids[1:]
    step = float(np.median(np.diff(t))) if n > 1 else 0.0
    later = np.searchsorted(t, t + size - 1e-6 * step, side="left")  # the first sample at least `size` seconds on
    # a pair whose window holds a hole (a gap, a masked span) is no pair: the hole is just before `later`
    whole = np.zeros(n, dtype=bool)
    inside = later < n
    whole[inside] = t[later[inside]] - t[inside] <= size + 1.5 * step
    if all_pairs:
        i = np.flatnonzero(whole)
        return i, later[i].astype(np.intp)
    starts = []
    k = 0
    while n and later[k] < n:
        if whole[k]:
            starts.append(k)
        k = int(later[k])  # the next pair starts where this one ended, or after the hole
    i = np.asarray(starts, dtype=np.intp)
    return i, later[i].astype(np.intp)


def relative_errors_deg(q_ref: ArrayLike, q_dev: ArrayLike, i: ArrayLike, j: ArrayLike) -> FloatArray:
    """Relative orientation error of each pair ``(i[k], j[k])``, degrees: the angle of
    ``(q_ref[i]* q_ref[j])* (q_dev[i]* q_dev[j])``. ``q_ref`` and ``q_dev`` are ``q_ab`` of the same frames at
    the same samples, (T, 4) scalar first."""
    ref, dev = np.asarray(q_ref, dtype=float), np.asarray(q_dev, dtype=float)
    i, j = np.asarray(i, dtype=np.intp), np.asarray(j, dtype=np.intp)
    return np.degrees(angle_between(multiply(conjugate(ref[i]), ref[j]), multiply(conjugate(dev[i]), dev[j])))


def heading_error_deg(q_ref: ArrayLike, q_dev: ArrayLike) -> FloatArray:
    """The signed heading error, degrees: the part about the vertical (z of frame a) of the earth-frame error
    rotation ``q_dev q_ref*`` (BROAD's heading error with its sign), unwrapped along the samples."""
    e = multiply(np.asarray(q_dev, dtype=float), conjugate(np.asarray(q_ref, dtype=float)))
    return np.degrees(np.unwrap(2.0 * np.arctan2(e[:, 3] * np.sign(e[:, 0] + (e[:, 0] == 0)), np.abs(e[:, 0]))))


#: Above this reference angular rate (rad/s, 1 s moving mean) a sample is "in motion"; below, "at rest".
REST_RATE_RAD_S = 0.1


@dataclass(frozen=True)
class Thresholds:
    """The levels the errors over time decide by (a score's ``settling`` and ``by_motion``).

    Attributes:
        settle_deg: the total error (its moving RMS over ``smooth_s``) is settled at or under this, degrees.
        hold_s: for at least this long (or to the end), seconds.
        smooth_s: the moving RMS's width, seconds.
        min_excursion_s: an excursion over ``settle_deg`` shorter than this is none (a spike of a few milliseconds),
            seconds; 0: every one counts.
        rest_rad_s: the reference is at rest under this angular rate (1 s moving mean), rad/s.
    """

    settle_deg: float = 2.0
    hold_s: float = 2.0
    smooth_s: float = 0.5
    min_excursion_s: float = 0.0
    rest_rad_s: float = REST_RATE_RAD_S

    def __post_init__(self) -> None:
        for name in ("settle_deg", "hold_s", "smooth_s", "min_excursion_s", "rest_rad_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (value >= 0 and value < float("inf")):
                raise ImubenchError(f"{name}: expected a non-negative number, got {value!r}", option=name)
        if not self.smooth_s > 0 or not self.settle_deg > 0:
            raise ImubenchError("settle_deg and smooth_s: expected positive numbers", option="settle_deg" if not self.settle_deg > 0 else "smooth_s")

    def settling(self, t_s: ArrayLike, error_deg: ArrayLike) -> Settling:
        """:func:`settling` of ``error_deg`` at the times ``t_s`` by these levels."""
        return settling(t_s, error_deg, threshold_deg=self.settle_deg, hold_s=self.hold_s, smooth_s=self.smooth_s,
                        min_excursion_s=self.min_excursion_s)


def in_motion(t_s: ArrayLike, q_ref: ArrayLike, *, threshold_rad_s: float = REST_RATE_RAD_S, smooth_s: float = 1.0) -> NDArray[np.bool_]:
    """Which samples are in motion: the reference's angular rate (the angle between consecutive attitudes over
    their interval), averaged over ``smooth_s`` seconds, above ``threshold_rad_s``. Across a hole in the samples
    (an interval over 5 times the median) the rate is not taken: those intervals count as at rest."""
    t, q = np.asarray(t_s, dtype=float), np.asarray(q_ref, dtype=float)
    n = len(t)
    if n < 2:
        return np.zeros(n, dtype=bool)
    dt = np.diff(t)
    step = float(np.median(dt))
    angle = angle_between(q[:-1], q[1:])
    rate = np.where(dt <= 5.0 * step, angle / np.where(dt > 0, dt, np.inf), 0.0)
    rate = np.concatenate([rate[:1], rate])  # the rate into each sample; the first takes the second's
    width = max(1, int(round(smooth_s / step)))
    c = np.concatenate([[0.0], np.cumsum(rate)])
    lo = np.clip(np.arange(n) - width // 2, 0, n)
    hi = np.clip(np.arange(n) + width - width // 2, 0, n)
    return (c[hi] - c[lo]) / (hi - lo) > threshold_rad_s


@dataclass(frozen=True)
class Drift:
    """A drift rate (degrees per minute) and its interval.

    Attributes:
        rate_deg_per_min: the least-squares slope of the error against time.
        ci_deg_per_min: its ``level`` interval (a moving-block bootstrap of the samples; NaN with too few blocks).
        level: the interval's nominal coverage.
        span_s: the time the slope is over.
    """

    rate_deg_per_min: float
    ci_deg_per_min: tuple[float, float]
    level: float
    span_s: float

    def as_dict(self) -> dict[str, object]:
        return {"rate_deg_per_min": self.rate_deg_per_min, "ci_deg_per_min": list(self.ci_deg_per_min), "level": self.level,
                "span_s": self.span_s}


def drift_rate(t_s: ArrayLike, error_deg: ArrayLike, *, block_s: float | None = None, n_boot: int = 1000, level: float = 0.95,
               seed: int = 0) -> Drift:
    """The slope of ``error_deg`` against ``t_s`` (seconds) in degrees per minute, with a moving-block bootstrap
    interval: blocks of ``block_s`` seconds of consecutive samples (by default an eighth of the span, at least
    10 s) are drawn with replacement and the line is fitted again (from the blocks' sums, so a draw costs no
    pass over the samples); the interval is a t interval (blocks less one degrees of freedom) on the draws'
    standard error, as the paired test's (:func:`imubench.core.intervals.t_half_width`: the draws' percentiles are too
    narrow with eight blocks). It holds the slope at its level when the error's correlation time is well under a
    block (bench/results/known_answers.md, for 5 s in ten minutes); an error that wanders over minutes makes it
    too narrow. Under five blocks: no interval (NaN)."""
    t, y = np.asarray(t_s, dtype=float), np.asarray(error_deg, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ImubenchError(f"expected times and errors of one shape, got {t.shape} and {y.shape}")
    n = len(t)
    nan = float("nan")
    if n < 3 or t[-1] - t[0] <= 0:
        return Drift(nan, (nan, nan), level, float(t[-1] - t[0]) if n else 0.0)
    tc = t - t.mean()
    slope = float(np.dot(tc, y - y.mean()) / np.dot(tc, tc))
    step = float(np.median(np.diff(t)))
    block_s = max(10.0, (t[-1] - t[0]) / 8.0) if block_s is None else block_s
    block = int(max(1, min(n, round(block_s / step)))) if step > 0 else n
    n_blocks = int(np.ceil(n / block))
    if n_blocks < 5:
        return Drift(slope * 60.0, (nan, nan), level, float(t[-1] - t[0]))
    rng = np.random.default_rng(seed)
    wrap = np.concatenate([np.arange(n), np.arange(block - 1)])  # every start has a full block
    tt, yy = tc[wrap], y[wrap]

    def sums(v: FloatArray) -> FloatArray:
        c = np.concatenate([[0.0], np.cumsum(v)])
        return c[block:block + n] - c[:n]

    s_t, s_y, s_tt, s_ty = sums(tt), sums(yy), sums(tt * tt), sums(tt * yy)
    starts = rng.integers(0, n, (n_boot, n_blocks))
    m = n_blocks * block
    st, sy, stt, sty = (s[starts].sum(axis=1) for s in (s_t, s_y, s_tt, s_ty))
    boot = (sty - st * sy / m) / (stt - st * st / m)
    half = t_half_width(boot, n_blocks, level)
    return Drift(slope * 60.0, ((slope - half) * 60.0, (slope + half) * 60.0), level, float(t[-1] - t[0]))


@dataclass(frozen=True)
class Excursion:
    """The error over the threshold after convergence: when it left (seconds from the first scored sample), how
    long until it settled again (None: not by the end), and its peak (degrees, of the moving RMS)."""

    start_s: float
    recovery_s: float | None
    peak_deg: float

    def as_dict(self) -> dict[str, object]:
        return {"start_s": self.start_s, "recovery_s": self.recovery_s, "peak_deg": self.peak_deg}


@dataclass(frozen=True)
class Settling:
    """Convergence and recovery of an error (module docstring): ``convergence_s`` from the first scored sample
    (None: it never settles), the ``excursions`` after it, and the definition's ``threshold_deg``, ``hold_s``
    and ``smooth_s``."""

    threshold_deg: float
    hold_s: float
    smooth_s: float
    convergence_s: float | None
    excursions: tuple[Excursion, ...]
    min_excursion_s: float = 0.0

    def as_dict(self) -> dict[str, object]:
        return {"threshold_deg": self.threshold_deg, "hold_s": self.hold_s, "smooth_s": self.smooth_s,
                "min_excursion_s": self.min_excursion_s, "convergence_s": self.convergence_s,
                "excursions": [e.as_dict() for e in self.excursions]}


def moving_rms(t_s: ArrayLike, values: ArrayLike, width_s: float) -> FloatArray:
    """The RMS of ``values`` over a centred window of ``width_s`` seconds (by time: holes in ``t_s`` shrink it)."""
    t, v = np.asarray(t_s, dtype=float), np.asarray(values, dtype=float)
    c = np.concatenate([[0.0], np.cumsum(v * v)])
    lo = np.searchsorted(t, t - width_s / 2, side="left")
    hi = np.searchsorted(t, t + width_s / 2, side="right")
    return np.sqrt((c[hi] - c[lo]) / np.maximum(hi - lo, 1))


def settling(t_s: ArrayLike, error_deg: ArrayLike, *, threshold_deg: float = 2.0, hold_s: float = 2.0,
             smooth_s: float = 0.5, min_excursion_s: float = 0.0) -> Settling:
    """Convergence time and recoveries of ``error_deg`` (degrees at the times ``t_s``, seconds; module docstring). A
    stretch over the threshold shorter than ``min_excursion_s`` (seconds from its first sample to the next under it) is
    taken as under it: no excursion, and no break in a settled stretch."""
    t, e = np.asarray(t_s, dtype=float), np.asarray(error_deg, dtype=float)
    if t.shape != e.shape or t.ndim != 1:
        raise ImubenchError(f"expected times and errors of one shape, got {t.shape} and {e.shape}")
    if not len(t):
        return Settling(threshold_deg, hold_s, smooth_s, None, (), min_excursion_s)
    smooth = moving_rms(t, e, smooth_s)
    under = smooth <= threshold_deg
    if min_excursion_s > 0:  # a spike over the threshold shorter than this is no excursion
        edges = np.flatnonzero(np.diff(under.astype(np.int8))) + 1
        for a, b in zip(np.concatenate([[0], edges]), np.concatenate([edges, [len(t)]])):
            if not under[a] and b < len(t) and t[b] - t[a] < min_excursion_s:
                under[a:b] = True
    edges = np.flatnonzero(np.diff(under.astype(np.int8))) + 1
    starts, stops = np.concatenate([[0], edges]), np.concatenate([edges, [len(t)]])  # runs of one value: [start, stop)
    runs = [(int(a), int(b)) for a, b in zip(starts, stops)]
    # a settled run: under the threshold for hold_s, or to the end of the recording
    settled = [bool(under[a]) and (t[b - 1] - t[a] >= hold_s or b == len(t)) for a, b in runs]
    first = next((k for k, ok in enumerate(settled) if ok), None)
    if first is None:
        return Settling(threshold_deg, hold_s, smooth_s, None, (), min_excursion_s)
    t0 = float(t[0])
    convergence = float(t[runs[first][0]] - t0)
    excursions = []
    k = first + 1
    while k < len(runs):
        a = runs[k][0]  # the error leaves (this run is over the threshold)
        nxt = next((j for j in range(k + 1, len(runs)) if settled[j]), None)
        end = runs[nxt][0] if nxt is not None else len(t)
        excursions.append(Excursion(float(t[a] - t0), float(t[end] - t[a]) if nxt is not None else None, float(smooth[a:end].max())))
        if nxt is None:
            break
        k = nxt + 1
    return Settling(threshold_deg, hold_s, smooth_s, convergence, tuple(excursions), min_excursion_s)


def heading_drift(t_s: ArrayLike, q_ref: ArrayLike, q_dev: ArrayLike, **kwargs) -> Drift:
    """The heading error's drift rate (:func:`drift_rate` of :func:`heading_error_deg`), degrees per minute."""
    return drift_rate(t_s, heading_error_deg(q_ref, q_dev), **kwargs)
