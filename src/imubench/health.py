"""Data-health checks: what in a recording makes a score wrong without any reader noticing (pure numpy).

Each check looks at one stream and returns :class:`Finding` s, each with its counts and the
time spans concerned (on the stream's own clock):

==============  =====================================================================  ========
check           finds                                                                  maskable
==============  =====================================================================  ========
``saturation``  raw samples stuck at the extreme of an axis, in two or more runs (or    yes
                one long one) several times the axis's typical run of equal values
``repeated``    raw rows or attitudes identical to the previous one, 5 or more in a     yes
                row (a stuck sensor, a frozen filter, a re-sent packet)
``gap``         intervals over 10 times the median (and over 50 ms)                     no
``clock_jump``  intervals over 1 s and over 100 times the median                        no
``magnitude``   an accelerometer norm at rest off gravity, a field outside 15-100 uT    no
``units``       a gyro whose rates are 57 times (or 1/57) the reference's: deg/s        no
``glitch``      reference steps no rigid body makes (over ``MAX_RIGID_RATE_RAD_S``     yes
                between frames: marker swaps, a flipped fit), and frames whose markers
                miss the rigid layout (``imubench.markers.MAX_FIT_RESIDUAL_M``)
``truncated``   a file that ends inside its last line (cut short)                       no
``gap_filled``  reference frames whose every marker moves as one cubic (fourth           yes
                differences at noise-free zero): spans a mocap system filled by a spline
``reference_    (after the alignment, physics or rig) reference spans that turn         yes
rate``          otherwise than the gyro: gap-filled mocap, marker swaps
``magnetic_     (after the alignment) spans where the field is not the recording's      yes
disturbance``   fixed field: a magnet or iron near the path or on the device
``reference_    a dataset whose synchronisation is known to be off (BROAD: 1/240 s)     no
clock``
==============  =====================================================================  ========

``reference_rate`` and ``magnetic_disturbance`` come from :func:`from_alignment` (the physics or rig
alignment's spans), on the reference's clock; ``reference_clock`` from the BROAD reader.

A check refuses (``ImubenchError``) only where the data cannot be what the format says (the
readers do that); here everything is real data that may be unusable: it is flagged, and with
``mask_unhealthy`` (``--mask-unhealthy``) the maskable spans are left out of the fit and the
score (:func:`mask_attitude`). Nothing flagged is scored silently: the result lists it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.filters import runs as _runs
from imubench.core.series import STANDARD_GRAVITY, AttitudeSeries, ImuSeries
from imubench.markers import FILLED_MASK, MAX_FIT_RESIDUAL_M, MISFIT_MASK

#: A hand-turned rig (or a body) never turns faster than this between two reference frames, rad/s
#: (2000 deg/s, the range of the fastest MEMS gyros; 20 deg between 100 Hz frames).
MAX_RIGID_RATE_RAD_S = 35.0
#: Reference frames between two impossible steps closer than this are all part of one glitch, seconds.
GLITCH_SPAN_S = 1.0
#: Samples at an axis's extreme in a row (at least) that can make it saturated.
SATURATION_RUN = 3
#: Identical samples in a row that make a stream stuck.
REPEAT_RUN = 5
#: An interval is a gap beyond this many median intervals (and ``GAP_MIN_S``).
GAP_FACTOR, GAP_MIN_S = 10.0, 0.05
#: An interval is a clock jump beyond this many median intervals and ``JUMP_MIN_S``.
JUMP_FACTOR, JUMP_MIN_S = 100.0, 1.0
#: After a raw span is unhealthy, the attitude estimated from it is masked this much longer
#: (a filter needs time to recover from a saturated gyro), seconds.
SETTLE_S = 1.0
#: The spans listed per finding (the count covers all).
MAX_SPANS = 20
#: A plausible earth field, microtesla (the earth's is 25-65; indoors 15-100).
FIELD_UT = (15.0, 100.0)
#: Gravity norm at rest may differ from standard gravity by this fraction before it is flagged.
GRAVITY_TOLERANCE = 0.2


@dataclass(frozen=True)
class Finding:
    """One health problem of one stream.

    Attributes:
        stream: the stream: ``reference``, a device name, or ``NAME (raw)`` for its raw IMU data.
        check: the check's name (the table of :mod:`imubench.health`).
        message: what was found, with the figures, for a person.
        count: the samples concerned.
        n_samples: the stream's samples.
        spans_s: the first :data:`MAX_SPANS` time spans ``(start, end)`` concerned, seconds on ``clock``.
        clock: the clock of ``spans_s``.
        maskable: the spans can be left out (``--mask-unhealthy``).
        masked: they were.
    """

    stream: str
    check: str
    message: str
    count: int
    n_samples: int
    spans_s: tuple[tuple[float, float], ...] = ()
    clock: str = ""
    maskable: bool = False
    masked: bool = False
    all_spans: NDArray[np.float64] | None = dataclasses.field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict[str, Any]:
        return {"stream": self.stream, "check": self.check, "message": self.message, "count": self.count,
                "n_samples": self.n_samples, "spans_s": [list(s) for s in self.spans_s], "clock": self.clock,
                "maskable": self.maskable, "masked": self.masked}

    def line(self) -> str:
        """One line for the terminal."""
        where = ""
        if self.spans_s:
            n = len(self.all_spans) if self.all_spans is not None else len(self.spans_s)
            where = f"; {n} span(s), the first at {self.spans_s[0][0]:.3f}-{self.spans_s[0][1]:.3f} s"
        state = " [masked]" if self.masked else " (--mask-unhealthy leaves it out)" if self.maskable else ""
        return f"{self.stream}: {self.check}: {self.message}{where}{state}"


def _finding(stream: str, check: str, message: str, t: NDArray[np.float64], runs: NDArray[np.int64], clock: str,
             maskable: bool) -> Finding:
    spans = np.column_stack([t[runs[:, 0]], t[runs[:, 1] - 1]]) if len(runs) else np.empty((0, 2))
    count = int((runs[:, 1] - runs[:, 0]).sum()) if len(runs) else 0
    return Finding(stream, check, message, count, len(t), tuple((float(a), float(b)) for a, b in spans[:MAX_SPANS]), clock,
                   maskable, all_spans=spans)


def _saturation(imu: ImuSeries, stream: str) -> list[Finding]:
    out = []
    triads = {"gyro": (imu.gyr_rad_s, "rad/s"), "accelerometer": (imu.acc_m_s2, "m/s^2"), "magnetometer": (imu.mag_uT, "uT")}
    for name, (values, unit) in triads.items():
        if values is None:
            continue
        stuck = np.zeros(len(imu), dtype=bool)
        axes = []
        for j, axis in enumerate("xyz"):
            v = values[:, j]
            # quantised or held data (a magnetometer read at a quarter of the rate) repeat values anywhere:
            # a run counts at the extreme only if it is several times this axis's typical run
            typical = len(v) / (1 + int(np.count_nonzero(v[1:] != v[:-1])))
            min_run = max(SATURATION_RUN, int(np.ceil(3 * typical)))
            for extreme in (v.max(), v.min()):
                if extreme == 0.0:
                    continue
                runs = _runs(v == extreme, min_run)
                # clipping recurs at the same value in separate events; a single slow peak does not (unless it is long)
                if len(runs) >= 2 or (len(runs) == 1 and runs[0, 1] - runs[0, 0] >= 10 * min_run):
                    stuck[np.concatenate([np.arange(a, b) for a, b in runs])] = True
                    axes.append(f"{axis} at {extreme:+.4g} {unit}")
        if stuck.any():
            runs = _runs(stuck, 1)
            n = int(stuck.sum())
            out.append(_finding(stream, "saturation", f"{name} stuck at its extreme ({', '.join(axes)}) in {n} samples "
                                f"({n / len(imu):.1%}): the sensor's range was exceeded there", imu.t_s, runs, imu.clock, True))
    return out


def _repeated(t: NDArray[np.float64], rows: NDArray[np.float64], stream: str, clock: str, what: str) -> list[Finding]:
    same = np.zeros(len(t), dtype=bool)
    same[1:] = (rows[1:] == rows[:-1]).all(axis=1)
    # a run of identical samples includes the first of them
    start = np.zeros(len(t), dtype=bool)
    start[:-1] = same[1:]
    runs = _runs(same | start, REPEAT_RUN)
    if not len(runs):
        return []
    n = int((runs[:, 1] - runs[:, 0]).sum())
    return [_finding(stream, "repeated", f"{n} {what} ({n / len(t):.1%}) repeat the previous one {REPEAT_RUN} or more times in a "
                     "row: a stuck sensor, a frozen output or re-sent data", t, runs, clock, True)]


def _intervals(t: NDArray[np.float64], stream: str, clock: str) -> list[Finding]:
    if len(t) < 3:
        return []
    dt = np.diff(t)
    median = float(np.median(dt))
    out = []
    jump = (dt > JUMP_FACTOR * median) & (dt > JUMP_MIN_S)
    gap = (dt > GAP_FACTOR * median) & (dt > GAP_MIN_S) & ~jump
    for check, flag, what in (("clock_jump", jump, "clock jump(s)"), ("gap", gap, "gap(s)")):
        idx = np.flatnonzero(flag)
        if not len(idx):
            continue
        spans = np.column_stack([t[idx], t[idx + 1]])
        longest = float(dt[idx].max())
        message = (f"{len(idx)} {what} of up to {longest:.3g} s (median interval {median * 1e3:.3g} ms), "
                   f"{float(dt[idx].sum()):.3g} s in all")
        if check == "clock_jump":
            message += ": the clock was reset or a recording paused; one clock line cannot hold across it"
        out.append(Finding(stream, check, message, len(idx), len(t), tuple((float(a), float(b)) for a, b in spans[:MAX_SPANS]),
                           clock, False, all_spans=spans))
    return out


def check_imu(imu: ImuSeries, stream: str) -> list[Finding]:
    """Saturation, repeated rows, gaps and clock jumps, and implausible magnitudes of raw IMU data."""
    out = _saturation(imu, stream)
    rows = np.column_stack([imu.gyr_rad_s, imu.acc_m_s2] + ([imu.mag_uT] if imu.mag_uT is not None else []))
    out += _repeated(imu.t_s, rows, stream, imu.clock, "rows")
    out += _intervals(imu.t_s, stream, imu.clock)
    rest = np.linalg.norm(imu.gyr_rad_s, axis=1) < 0.1
    acc = np.linalg.norm(imu.acc_m_s2[rest] if rest.sum() >= 10 else imu.acc_m_s2, axis=1)
    g = float(np.median(acc))
    if abs(g / STANDARD_GRAVITY - 1) > GRAVITY_TOLERANCE:
        out.append(Finding(stream, "magnitude", f"the accelerometer's median norm {'at rest ' if rest.sum() >= 10 else ''}is "
                           f"{g:.2f} m/s^2, not gravity's {STANDARD_GRAVITY:.2f}: a scale or unit error, or no rest", len(acc), len(imu),
                           clock=imu.clock))
    if imu.mag_uT is not None:
        field = float(np.median(np.linalg.norm(imu.mag_uT, axis=1)))
        if not FIELD_UT[0] <= field <= FIELD_UT[1]:
            out.append(Finding(stream, "magnitude", f"the magnetometer's median norm is {field:.1f} uT, outside the "
                               f"{FIELD_UT[0]:g}-{FIELD_UT[1]:g} uT of the earth's field indoors: a disturbance, a scale or "
                               "a unit error", len(imu), len(imu), clock=imu.clock))
    return out


def _steps(att: AttitudeSeries) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The rotation angle between consecutive samples (rad) and the rate it implies (rad/s)."""
    angle = rot.angle_between(att.q_wxyz[1:], att.q_wxyz[:-1])
    return angle, angle / np.diff(att.t_s)


def check_attitude(att: AttitudeSeries, stream: str, *, reference: bool = False) -> list[Finding]:
    """Repeated (frozen) attitudes, gaps and clock jumps; for the ``reference``, glitches too."""
    out = _repeated(att.t_s, att.q_wxyz, stream, att.clock, "attitudes") if len(att) > REPEAT_RUN else []
    out += _intervals(att.t_s, stream, att.clock)
    if reference and len(att) > 2:
        angle, rate = _steps(att)
        bad = rate > MAX_RIGID_RATE_RAD_S
        if bad.any():
            steps = np.flatnonzero(bad)
            flag = np.zeros(len(att), dtype=bool)
            flag[steps] = flag[steps + 1] = True  # both frames of a step
            # a glitch jumps away and back: the frames between two steps less than GLITCH_SPAN_S apart are suspect too
            for a, b in zip(steps[:-1], steps[1:]):
                if att.t_s[b] - att.t_s[a] < GLITCH_SPAN_S:
                    flag[a:b + 2] = True
            merged = _runs(flag, 1)
            out.append(_finding(stream, "glitch", f"{len(steps)} step(s) between consecutive frames of up to "
                                f"{np.degrees(angle[bad].max()):.1f} deg ({rate[bad].max():.0f} rad/s, no rigid body turns faster "
                                f"than {MAX_RIGID_RATE_RAD_S:g}): marker swaps or a flipped fit", att.t_s, merged, att.clock, True))
    misfit = att.masks.get(MISFIT_MASK) if reference else None
    if misfit is not None and misfit.any():
        n = int(misfit.sum())
        out.append(_finding(stream, "glitch", f"{n} frame(s) whose markers miss the rigid layout by more than "
                            f"{MAX_FIT_RESIDUAL_M * 1e3:g} mm RMS: a swapped or ghost marker", att.t_s, _runs(misfit, 1),
                            att.clock, True))
    filled = att.masks.get(FILLED_MASK) if reference else None
    if filled is not None and filled.any():
        out.append(_finding(stream, "gap_filled", f"{int(filled.sum())} frame(s) where every marker moves as one cubic: spans filled "
                            "across a gap (a spline), not measured", att.t_s, _runs(filled, 1), att.clock, True))
    return out


def check_units(gyro: ImuSeries, reference: AttitudeSeries, stream: str) -> list[Finding]:
    """A gyro whose rates are about 57 times (deg/s) or 1/57 of the reference's: compared by the 99th
    percentile of the rate magnitudes, which needs neither clock nor frames (the 99th, not a lower one: at
    rest the reference's rate is its differentiation noise; the two agree to 2 % on trials A-D and BROAD)."""
    if len(reference) < 10:
        return []
    ref_rates = np.linalg.norm(rot.angular_rate(reference.t_s, reference.q_wxyz), axis=1)
    r, g = float(np.percentile(ref_rates, 99)), float(np.percentile(np.linalg.norm(gyro.gyr_rad_s, axis=1), 99))
    if r < 0.05 or g <= 0:
        return []
    ratio = g / r
    if not 1 / 3 <= ratio <= 3:
        hint = " (deg/s given as rad/s?)" if 30 <= ratio <= 110 else " (rad/s given as deg/s?)" if 1 / 110 <= ratio <= 1 / 30 else ""
        return [Finding(stream, "units", f"the gyro's rates are {ratio:.3g} times the reference's (99th percentiles "
                        f"{g:.3g} and {r:.3g} rad/s){hint}", len(gyro), len(gyro), clock=gyro.clock)]
    return []


def spans_of(findings: Sequence[Finding], stream: str) -> NDArray[np.float64]:
    """Every maskable span of ``stream``'s findings, ``(K, 2)`` seconds."""
    spans = [f.all_spans for f in findings if f.stream == stream and f.maskable and f.all_spans is not None and len(f.all_spans)]
    return np.concatenate(spans) if spans else np.empty((0, 2))


def mask_attitude(att: AttitudeSeries, spans: NDArray[np.float64], *, settle_s: float = 0.0) -> tuple[AttitudeSeries, int]:
    """``att`` without its samples inside ``spans`` (each extended by ``settle_s`` after its end), which
    become gaps (never interpolated across); and how many were removed."""
    if not len(spans):
        return att, 0
    t = att.t_s
    bad = np.zeros(len(t), dtype=bool)
    for start, end in spans:
        bad |= (t >= start) & (t <= end + settle_s)
    if not bad.any():
        return att, 0
    if bad.all():
        return att, 0  # nothing would be left: flagged, not masked (the caller reports it)
    kept = att.subset(~bad)
    return dataclasses.replace(kept, gap_t_s=np.concatenate([att.gap_t_s, t[bad]])), int(bad.sum())


#: The alignment diagnostics that hold reference-time spans, and the finding each becomes: (stream
#: suffix, check, what it means).
ALIGNMENT_SPANS = {
    "reference_rate_spans_s": ("reference", "reference_rate", "the reference turns otherwise than the gyro (by more than 0.1 rad/s "
                               "and 10 times the recording's median difference): a span filled across a gap, or markers swapped; "
                               "its attitude is not the rig's"),
    "field_disturbed_spans_s": ("{name} (raw)", "magnetic_disturbance", "the magnetometer does not measure the recording's fixed field: "
                                "a magnet or iron near the path or on the device; a magnetic estimator's heading is disturbed there"),
}


def from_alignment(name: str, diagnostics: Any, reference: AttitudeSeries) -> list[Finding]:
    """The findings an alignment of device ``name`` makes on the way (its diagnostics' spans, reference time)."""
    out = []
    for key, (stream, check, message) in ALIGNMENT_SPANS.items():
        spans = np.asarray(diagnostics.get(key) or [], dtype=float).reshape(-1, 2)
        if not len(spans):
            continue
        t = reference.t_s
        count = int(sum(((t >= a) & (t <= b)).sum() for a, b in spans))
        total = float(np.sum(spans[:, 1] - spans[:, 0]))
        out.append(Finding(stream.format(name=name), check, f"{message} ({len(spans)} span(s), {total:.1f} s)", count, len(t),
                           tuple((float(a), float(b)) for a, b in spans[:MAX_SPANS]), reference.clock, True, all_spans=spans))
    return out


def check_streams(reference: AttitudeSeries, attitudes: Mapping[str, AttitudeSeries], raw: Mapping[str, ImuSeries],
                  found: Sequence[Finding] = (), *, mask_unhealthy: bool = False
                  ) -> tuple[AttitudeSeries, dict[str, AttitudeSeries], tuple[Finding, ...]]:
    """The data-health findings of every stream, after ``found`` (the readers' own); with
    ``mask_unhealthy``, the reference and the attitudes without their maskable spans (a raw device's
    spans mask its estimated attitude for :data:`SETTLE_S` more, while its filter
    recovers). Returns the reference and attitudes to use, and the findings (``masked`` set)."""
    findings = list(found) + check_attitude(reference, "reference", reference=True)
    for name, att in attitudes.items():
        if name in raw:
            findings += check_imu(raw[name], f"{name} (raw)")
            findings += check_units(raw[name], reference, f"{name} (raw)")
        findings += check_attitude(att, name)
    if not mask_unhealthy:
        return reference, dict(attitudes), tuple(findings)
    masked_streams = set()
    reference, n = mask_attitude(reference, spans_of(findings, "reference"))
    if n:
        masked_streams.add("reference")
    out = {}
    for name, att in attitudes.items():
        att, n_own = mask_attitude(att, spans_of(findings, name))
        att, n_raw = mask_attitude(att, spans_of(findings, f"{name} (raw)"), settle_s=SETTLE_S)
        masked_streams |= {name} if n_own else set()
        masked_streams |= {f"{name} (raw)"} if n_raw else set()
        out[name] = att
    findings = [dataclasses.replace(f, masked=f.maskable and f.stream in masked_streams) for f in findings]
    return reference, out, tuple(findings)


def alignment_findings(reference: AttitudeSeries, alignments: Mapping[str, Any], findings: tuple[Finding, ...],
                        mask_unhealthy: bool) -> tuple[AttitudeSeries, tuple[Finding, ...]]:
    """The findings the alignments made (:func:`from_alignment`: reference spans that turn
    otherwise than the gyro, a disturbed field), after the others; with ``mask_unhealthy`` the reference
    without those spans (they are reference times), so that the score leaves them out."""
    found = [f for name, al in alignments.items() for f in from_alignment(name, al.diagnostics, reference)]
    if not found:
        return reference, findings
    if mask_unhealthy:
        spans = np.concatenate([f.all_spans for f in found])
        reference, n = mask_attitude(reference, spans)
        found = [dataclasses.replace(f, masked=bool(n)) for f in found]
    return reference, tuple(findings) + tuple(found)
