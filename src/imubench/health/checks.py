"""The built-in data-health checks (:data:`imubench.health.BUILTIN`): each a :class:`~imubench.health.Check` with
its thresholds, in the order they run. Pure numpy."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.filters import runs as _runs
from imubench.core.markers import FILLED_MASK, MAX_FIT_RESIDUAL_M, MISFIT_MASK
from imubench.core.series import NOMINAL_FIELD_UT, STANDARD_GRAVITY, AttitudeSeries, ImuSeries, stamp_jitter
from imubench.health import MAX_SPANS, Check, Finding, Target, finding_of_runs, finding_of_spans

#: A hand-turned rig (or a body) never turns faster than this between two reference frames, rad/s
#: (2000 deg/s, the range of the fastest MEMS gyros; 20 deg between 100 Hz frames).
MAX_RIGID_RATE_RAD_S = 35.0
#: Reference frames between two impossible steps closer than this are all part of one glitch, seconds.
GLITCH_SPAN_S = 1.0
#: Samples at an axis's extreme in a row (at least) that can make it saturated.
SATURATION_RUN = 3
#: Identical samples in a row that make a stream stuck.
REPEAT_RUN = 5
#: An interval is reported as a gap beyond this many median intervals (and ``GAP_FINDING_MIN_S``) (not the estimators'
#: rule for the holes they restart at, :data:`imubench.estimators.RESTART_GAP_FACTOR`).
GAP_FINDING_FACTOR, GAP_FINDING_MIN_S = 10.0, 0.05
#: An interval is a clock jump beyond this many median intervals and ``JUMP_MIN_S``.
JUMP_FACTOR, JUMP_MIN_S = 100.0, 1.0
#: A plausible earth field, microtesla (the earth's is 25-65; indoors 15-100).
FIELD_UT = (15.0, 100.0)
#: Gravity norm at rest may differ from standard gravity by this fraction before it is flagged.
GRAVITY_TOLERANCE = 0.2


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
            out.append(finding_of_runs(stream, "saturation", f"{name} stuck at its extreme ({', '.join(axes)}) in {n} samples "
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
    return [finding_of_runs(stream, "repeated", f"{n} {what} ({n / len(t):.1%}) repeat the previous one {REPEAT_RUN} or more times in a "
                     "row: a stuck sensor, a frozen output or re-sent data", t, runs, clock, True)]


def _repeated_of(target: Target) -> list[Finding]:
    """Repeated raw rows (all three triads), or repeated attitudes (a stream longer than :data:`REPEAT_RUN`)."""
    s = target.series
    if isinstance(s, ImuSeries):
        rows = np.column_stack([s.gyr_rad_s, s.acc_m_s2] + ([s.mag_uT] if s.mag_uT is not None else []))
        return _repeated(s.t_s, rows, target.stream, s.clock, "rows")
    return _repeated(s.t_s, s.q_wxyz, target.stream, s.clock, "attitudes") if len(s) > REPEAT_RUN else []


def _intervals(t: NDArray[np.float64], stream: str, clock: str, which: str) -> list[Finding]:
    """The ``which`` (``clock_jump`` or ``gap``) intervals of the stamps ``t``."""
    if len(t) < 3:
        return []
    dt = np.diff(t)
    median = float(np.median(dt))
    out = []
    jump = (dt > JUMP_FACTOR * median) & (dt > JUMP_MIN_S)
    gap = (dt > GAP_FINDING_FACTOR * median) & (dt > GAP_FINDING_MIN_S) & ~jump
    for check, flag, what in (("clock_jump", jump, "clock jump(s)"), ("gap", gap, "gap(s)")):
        if check != which:
            continue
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


#: Raw stamps that stray from one rate's line by more than this share of an interval are said (check ``jitter``).
JITTER_FINDING = 0.1


def _jitter(target: Target) -> list[Finding]:
    """Raw stamps that stray from one rate's line (:func:`imubench.core.series.stamp_jitter`): a fixed-rate filter
    runs at the line's rate on them, whose samples are then placed that far from when they were taken."""
    t = target.series.t_s
    if len(t) < 10:
        return []
    interval, worst, rms = stamp_jitter(t)
    if not interval > 0 or worst <= JITTER_FINDING * interval:
        return []
    return [Finding(target.stream, "jitter", f"the stamps stray up to {worst * 1e3:.3g} ms ({rms * 1e3:.3g} ms RMS) from one rate's line at "
                    f"{interval * 1e3:.4g} ms intervals ({1.0 / interval:.6g} Hz): a fixed-rate filter runs at that rate, each sample placed "
                    "where the line puts it", 0, len(t), clock=target.series.clock)]


def _magnitude(target: Target) -> list[Finding]:
    """The accelerometer's norm at rest against gravity, the magnetometer's against the earth's field indoors."""
    imu, stream, out = target.series, target.stream, []
    rest = np.linalg.norm(imu.gyr_rad_s, axis=1) < 0.1
    acc = np.linalg.norm(imu.acc_m_s2[rest] if rest.sum() >= 10 else imu.acc_m_s2, axis=1)
    g = float(np.median(acc))
    if abs(g / STANDARD_GRAVITY - 1) > GRAVITY_TOLERANCE:
        out.append(Finding(stream, "magnitude", f"the accelerometer's median norm {'at rest ' if rest.sum() >= 10 else ''}is "
                           f"{g:.2f} m/s^2, not gravity's {STANDARD_GRAVITY:.2f}: a scale or unit error, or no rest", len(acc), len(imu),
                           clock=imu.clock))
    if imu.mag_uT is not None and imu.mag_units != "uT":  # its norm is no measurement: said, as a check not made
        out.append(Finding(stream, "magnitude", "the magnetometer is declared in arbitrary units: its field strength is not "
                           f"checked, only its direction is used (scaled to a median {NOMINAL_FIELD_UT:g} uT)", 0, len(imu), clock=imu.clock))
    elif imu.mag_uT is not None:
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


def _glitch(target: Target) -> list[Finding]:
    """Reference steps no rigid body makes (over :data:`MAX_RIGID_RATE_RAD_S` between frames)."""
    att, stream, out = target.series, target.stream, []
    if len(att) > 2:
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
            out.append(finding_of_runs(stream, "glitch", f"{len(steps)} step(s) between consecutive frames of up to "
                                f"{np.degrees(angle[bad].max()):.1f} deg ({rate[bad].max():.0f} rad/s, no rigid body turns faster "
                                f"than {MAX_RIGID_RATE_RAD_S:g}): marker swaps or a flipped fit", att.t_s, merged, att.clock, True))
    return out


def _rigid_fit(target: Target) -> list[Finding]:
    """Reference frames whose markers miss the rigid layout (a swapped or ghost marker): findings ``glitch``."""
    att, stream, out = target.series, target.stream, []
    misfit = att.masks.get(MISFIT_MASK)
    if misfit is not None and misfit.any():
        n = int(misfit.sum())
        out.append(finding_of_runs(stream, "glitch", f"{n} frame(s) whose markers miss the rigid layout by more than "
                            f"{MAX_FIT_RESIDUAL_M * 1e3:g} mm RMS: a swapped or ghost marker", att.t_s, _runs(misfit, 1),
                            att.clock, True))
    return out


def _gap_filled(target: Target) -> list[Finding]:
    """Reference frames where every marker moves as one cubic: spans a mocap system filled by a spline."""
    att, stream, out = target.series, target.stream, []
    filled = att.masks.get(FILLED_MASK)
    if filled is not None and filled.any():
        out.append(finding_of_runs(stream, "gap_filled", f"{int(filled.sum())} frame(s) where every marker moves as one cubic: spans filled "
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


def _alignment_spans(key: str, stream: str, check: str, message: str) -> Callable[[Target], list[Finding]]:
    """The check of an alignment's diagnostic ``key`` (reference-time spans): one finding of ``stream`` (``{name}``: the device) over them."""

    def run(target: Target) -> list[Finding]:
        spans = np.asarray(target.series.get(key) or [], dtype=float).reshape(-1, 2)
        return [finding_of_spans(stream.format(name=target.device), check, message, spans, target.reference)] if len(spans) else []

    return run


# the built-in checks, in the order they run (imubench.health.BUILTIN)
SATURATION = Check(id="saturation",
                   kinds=("raw",),
                   run=lambda t: _saturation(t.series, t.stream),
                   maskable=True,
                   thresholds={"min_run_samples": SATURATION_RUN, "typical_runs": 3},
                   summary="raw samples stuck at the extreme of an axis, in two or more runs (or one long one)")
REPEATED = Check(id="repeated",
                 kinds=("raw", "attitude", "reference"),
                 run=lambda t: _repeated_of(t),
                 maskable=True,
                 thresholds={"min_run_samples": REPEAT_RUN},
                 summary="raw rows or attitudes identical to the previous one, 5 or more in a row")
CLOCK_JUMP = Check(id="clock_jump",
                   kinds=("raw", "attitude", "reference"),
                   run=lambda t: _intervals(t.series.t_s, t.stream, t.series.clock, "clock_jump"),
                   maskable=False,
                   thresholds={"median_intervals": JUMP_FACTOR, "min_s": JUMP_MIN_S},
                   summary="intervals over 1 s and over 100 times the median")
GAP = Check(id="gap",
            kinds=("raw", "attitude", "reference"),
            run=lambda t: _intervals(t.series.t_s, t.stream, t.series.clock, "gap"),
            maskable=False,
            thresholds={"median_intervals": GAP_FINDING_FACTOR, "min_s": GAP_FINDING_MIN_S},
            summary="intervals over 10 times the median (and over 50 ms)")
JITTER = Check(id="jitter",
               kinds=("raw",),
               run=_jitter,
               maskable=False,
               thresholds={"interval_share": JITTER_FINDING},
               summary="raw stamps that stray from one rate's line by over a tenth of an interval (a host's stamps)")
MAGNITUDE = Check(id="magnitude",
                  kinds=("raw",),
                  run=_magnitude,
                  maskable=False,
                  thresholds={"gravity_tolerance": GRAVITY_TOLERANCE, "field_uT": FIELD_UT},
                  summary="an accelerometer norm at rest off gravity, a field outside 15-100 uT")
GLITCH = Check(id="glitch",
               kinds=("reference",),
               run=_glitch,
               maskable=True,
               thresholds={"max_rigid_rate_rad_s": MAX_RIGID_RATE_RAD_S, "glitch_span_s": GLITCH_SPAN_S},
               summary="reference steps no rigid body makes (marker swaps, a flipped fit)")
RIGID_FIT = Check(id="rigid_fit",
                  kinds=("reference",),
                  run=_rigid_fit,
                  maskable=True,
                  thresholds={"max_fit_residual_m": MAX_FIT_RESIDUAL_M},
                  summary="reference frames whose markers miss the rigid layout (findings named glitch)")
GAP_FILLED = Check(id="gap_filled",
                   kinds=("reference",),
                   run=_gap_filled,
                   maskable=True,
                   thresholds={},
                   summary="reference frames whose every marker moves as one cubic: spans filled by a spline")
UNITS = Check(id="units",
              kinds=("raw",),
              run=lambda t: check_units(t.series, t.reference, t.stream),
              maskable=False,
              thresholds={"ratio": (1 / 3, 3)},
              summary="a gyro whose rates are 57 times (or 1/57) the reference's: deg/s")
REFERENCE_RATE = Check(id="reference_rate",
                       kinds=("alignment",),
                       run=_alignment_spans(
    "reference_rate_spans_s", "reference", "reference_rate", "the reference turns otherwise than the gyro (by more than 0.1 rad/s "
    "and 10 times the recording's median difference): a span filled across a gap, or markers swapped; its attitude is not the rig's"),
                       maskable=True,
                       thresholds={"rad_s": 0.1, "median_differences": 10},
                       summary="(after the alignment) reference spans that turn otherwise than the gyro")
MAGNETIC_DISTURBANCE = Check(id="magnetic_disturbance",
                             kinds=("alignment",),
                             run=_alignment_spans(
    "field_disturbed_spans_s", "{name} (raw)", "magnetic_disturbance", "the magnetometer does not measure the recording's fixed field: "
    "a magnet or iron near the path or on the device; a magnetic estimator's heading is disturbed there"),
                             maskable=True,
                             thresholds={},
                             summary="(after the alignment) spans where the field is not the recording's fixed field")
