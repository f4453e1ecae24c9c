"""Every built-in health check trips just past its documented threshold and stays quiet just inside it.

The thresholds are the decisions users read (the table of :mod:`imubench.health`), written here as the documented
numbers, not read from the code: a check whose limit moved (a run of 5 made 50, a 20 % tolerance made 60 %) fails one of
these pairs. Each case is built from plain arrays whose answer is known: a clean stream with one defect of a chosen size.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from imubench.core import rotations as rot
from imubench.core.markers import FILLED_MASK, MISFIT_MASK
from imubench.core.series import STANDARD_GRAVITY, AttitudeSeries, ImuSeries
from imubench.health import CHECKS, Target
from imubench.health import checks as hc

RATE_HZ = 100.0
N = 2000


def _turning_reference(n: int = N, rate_hz: float = RATE_HZ) -> AttitudeSeries:
    """A reference turning smoothly about a wandering axis (rad/s of order 1), 20 s at 100 Hz."""
    t = np.arange(n) / rate_hz
    rotvec = np.column_stack([0.8 * np.sin(0.7 * t), 0.6 * np.sin(1.1 * t + 1.0), 0.5 * np.sin(0.5 * t + 2.0)])
    return AttitudeSeries(t, rot.from_rotvec(rotvec), parent="world", child="body", source="test reference", clock="ref")


def _imu(n: int = N, *, acc_norm: float = STANDARD_GRAVITY, seed: int = 0, t: np.ndarray | None = None, held: tuple[int, int] | None = None
         ) -> ImuSeries:
    """A raw IMU at rest but for noise (every row differs): gravity of norm ``acc_norm`` on z, a 45 uT field; with ``held``
    (start, length) that many rows equal to the first of them."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE_HZ if t is None else t
    gyr = rng.normal(0.0, 1e-3, (n, 3))
    acc = np.array([0.0, 0.0, acc_norm]) + rng.normal(0.0, 1e-3, (n, 3))
    mag = np.array([20.0, 0.0, -40.0]) + rng.normal(0.0, 0.05, (n, 3))
    if held is not None:
        for arr in (gyr, acc, mag):
            arr[held[0] : held[0] + held[1]] = arr[held[0]]
    return ImuSeries(t, gyr, acc, mag, frame="sensor", source="test imu", clock="dev")


def _found(check: str, kind: str, series, reference: AttitudeSeries | None = None, finding: str | None = None) -> list:
    """The findings named ``finding`` (the check's id unless given) of the check ``check`` on ``series``."""
    reference = reference if reference is not None else _turning_reference()
    return [f for f in CHECKS[check].run(Target(kind, "s", series, reference, "dev")) if f.check == (finding or check)]


# --- repeated: REPEAT_RUN identical rows in a row -------------------------------------------------------------------------


@pytest.mark.parametrize("run, trips", [(5, True), (4, False)])
def test_repeated_rows_trip_at_the_documented_run(run, trips):
    imu = _imu(held=(500, run))
    found = _found("repeated", "raw", imu)
    assert bool(found) is trips
    if trips:
        assert found[0].count == run and found[0].spans_s[0] == pytest.approx((imu.t_s[500], imu.t_s[500 + run - 1]))


def test_the_documented_thresholds_are_the_checks():
    """The table of :mod:`imubench.health` and the thresholds each check reports say what the checks above decide by."""
    from imubench import health

    assert "5 or more" in health.__doc__ and "15-100 uT" in health.__doc__ and "over 10 times the median (and over 50 ms)" in health.__doc__
    assert hc.REPEATED.thresholds == {"min_run_samples": 5}
    assert hc.MAGNITUDE.thresholds == {"gravity_tolerance": 0.2, "field_uT": (15.0, 100.0)}


@pytest.mark.parametrize("run, trips", [(5, True), (4, False)])
def test_repeated_attitudes_trip_at_the_documented_run(run, trips):
    ref = _turning_reference()
    q = ref.q_wxyz.copy()
    q[800 : 800 + run] = q[800]
    frozen = AttitudeSeries(ref.t_s, q, parent="e", child="d", source="test filter", clock="dev")
    assert bool(_found("repeated", "attitude", frozen)) is trips


# --- magnitude: the accelerometer within GRAVITY_TOLERANCE of gravity, the field within FIELD_UT --------------------------


@pytest.mark.parametrize("factor, trips", [(1.22, True), (1.18, False), (0.78, True), (0.82, False)])
def test_accelerometer_norm_trips_just_past_its_tolerance(factor, trips):
    found = _found("magnitude", "raw", _imu(acc_norm=factor * STANDARD_GRAVITY))
    assert bool([f for f in found if "accelerometer" in f.message]) is trips


@pytest.mark.parametrize("strength, trips", [(13.5, True), (16.5, False), (110.0, True), (90.0, False)])
def test_field_norm_trips_outside_the_indoor_range(strength, trips):
    imu = _imu()
    direction = imu.mag_uT / np.linalg.norm(imu.mag_uT, axis=1, keepdims=True)
    imu = ImuSeries(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2, strength * direction, source="test imu", clock="dev")
    assert bool([f for f in _found("magnitude", "raw", imu) if "magnetometer" in f.message]) is trips


# --- gap and clock_jump: intervals against the median --------------------------------------------------------------------


@pytest.mark.parametrize("rate_hz, hole_s, check", [(100.0, 0.2, "gap"), (100.0, 0.04, None), (100.0, 0.09, None), (100.0, 3.0, "clock_jump"),
                                                    (100.0, 0.9, "gap"), (1000.0, 0.045, None), (1000.0, 0.055, "gap"), (1000.0, 0.5, "gap"),
                                                    (10.0, 5.0, None), (10.0, 11.0, "clock_jump")])
def test_an_interval_is_a_gap_or_a_jump_by_its_documented_limits(rate_hz, hole_s, check):
    """A gap is over 10 median intervals and 50 ms (at 100 Hz 0.09 s is 9 intervals; at 1 kHz 45 ms is 45 intervals but
    under 50 ms); a jump over 100 intervals and 1 s (0.9 s at 100 Hz is a gap; 5 s at 10 Hz is 50 intervals: a gap)."""
    t = np.arange(N) / rate_hz
    t[1000:] += hole_s - 1.0 / rate_hz
    imu = _imu(t=t)
    gaps, jumps = _found("gap", "raw", imu), _found("clock_jump", "raw", imu)
    if rate_hz == 10.0 and check is None:  # 5 s at 10 Hz: no jump, but a gap
        assert (bool(gaps), bool(jumps)) == (True, False)
        return
    assert (bool(gaps), bool(jumps)) == (check == "gap", check == "clock_jump")
    for f in gaps + jumps:
        assert f.count == 1 and f.spans_s[0] == pytest.approx((t[999], t[1000]))


# --- jitter: stamps off one rate's line by JITTER_FINDING of an interval -------------------------------------------------


@pytest.mark.parametrize("share, trips", [(0.2, True), (0.05, False)])
def test_jitter_trips_past_its_share_of_an_interval(share, trips):
    t = np.arange(N) / RATE_HZ
    t[::7] += share / RATE_HZ  # every seventh stamp late by that share of an interval
    assert bool(_found("jitter", "raw", _imu(t=t))) is trips


# --- saturation: runs at an axis's extreme ------------------------------------------------------------------------------


@pytest.mark.parametrize("clipped, trips", [(True, True), (False, False)])
def test_saturation_trips_on_a_clipped_axis_only(clipped, trips):
    t = np.arange(N) / RATE_HZ
    gyr = np.column_stack([6.0 * np.sin(2 * np.pi * 0.5 * t), 0.1 * np.cos(t), 0.05 * np.sin(3 * t)])
    if clipped:
        gyr[:, 0] = np.clip(gyr[:, 0], -5.0, 5.0)  # the peaks of a 6 rad/s swing held at a 5 rad/s range: one run per peak
    imu = ImuSeries(t, gyr, np.tile([0.0, 0.0, STANDARD_GRAVITY], (N, 1)), source="test imu", clock="dev")
    found = _found("saturation", "raw", imu)
    assert bool(found) is trips
    if trips:
        inside = np.abs(gyr[:, 0]) >= 5.0
        assert found[0].count == int(inside.sum())


# --- glitch: steps no rigid body makes ----------------------------------------------------------------------------------


@pytest.mark.parametrize("step_rad_s, trips", [(50.0, True), (25.0, False)])
def test_glitch_trips_past_the_fastest_rigid_rate(step_rad_s, trips):
    ref = _turning_reference()
    q = ref.q_wxyz.copy()
    kick = rot.from_rotvec(np.array([step_rad_s / RATE_HZ, 0.0, 0.0]))
    q[1000] = rot.multiply(q[1000], kick)  # one frame turned away and back
    glitched = AttitudeSeries(ref.t_s, q, parent="world", child="body", source="test reference", clock="ref")
    found = _found("glitch", "reference", glitched, glitched)
    assert bool(found) is trips
    if trips:
        assert found[0].spans_s[0][0] <= ref.t_s[1000] <= found[0].spans_s[0][1]


@pytest.mark.parametrize("mask, check, finding", [(MISFIT_MASK, "rigid_fit", "glitch"), (FILLED_MASK, "gap_filled", "gap_filled")])
def test_the_marker_masks_are_findings(mask, check, finding):
    ref = _turning_reference()
    flagged = np.zeros(len(ref), dtype=bool)
    flagged[300:340] = True
    marked = AttitudeSeries(ref.t_s, ref.q_wxyz, parent="world", child="body", source="test reference", clock="ref", masks={mask: flagged})
    found = _found(check, "reference", marked, marked, finding)
    assert [f.count for f in found] == [40]
    assert _found(check, "reference", ref, ref, finding) == []


# --- units: a gyro 57 times the reference ---------------------------------------------------------------------------------


@pytest.mark.parametrize("scale, trips", [(np.degrees(1.0), True), (1.0 / np.degrees(1.0), True), (4.0, True), (0.25, True), (2.5, False), (0.4, False), (1.0, False)])
def test_units_trip_at_a_factor_of_three_from_the_reference(scale, trips):
    ref = _turning_reference()
    w = rot.angular_rate(ref.t_s, ref.q_wxyz)
    imu = ImuSeries(ref.t_s, scale * w, np.tile([0.0, 0.0, STANDARD_GRAVITY], (len(ref), 1)), source="test imu", clock="dev")
    assert bool(_found("units", "raw", imu, ref)) is trips


# --- the alignment's spans --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("check, key", [("reference_rate", "reference_rate_spans_s"), ("magnetic_disturbance", "field_disturbed_spans_s")])
def test_an_alignments_spans_are_its_findings(check, key):
    ref = _turning_reference()
    found = _found(check, "alignment", {key: [[2.0, 3.0], [5.0, 5.5]]}, ref)
    assert len(found) == 1 and found[0].spans_s == ((2.0, 3.0), (5.0, 5.5))
    assert found[0].count == int(((ref.t_s >= 2.0) & (ref.t_s <= 3.0)).sum() + ((ref.t_s >= 5.0) & (ref.t_s <= 5.5)).sum())
    assert _found(check, "alignment", {key: []}, ref) == []


def test_a_clean_stream_has_no_findings():
    ref = _turning_reference()
    imu = _imu()
    imu = ImuSeries(imu.t_s, rot.angular_rate(ref.t_s, ref.q_wxyz) + imu.gyr_rad_s, imu.acc_m_s2, imu.mag_uT, source="test imu", clock="dev")
    assert [f.check for name in CHECKS for kind in CHECKS[name].kinds if kind in ("raw", "reference", "attitude")
            for f in CHECKS[name].run(Target(kind, "s", imu if kind == "raw" else ref, ref, "dev"))] == []


# --- what a finding says: its JSON, its line, the spans' counts ---------------------------------------------------------


def test_a_finding_as_json_and_as_a_line():
    from imubench.health import Finding

    spans = np.array([[1.0, 2.0], [3.0, 3.5], [7.0, 9.0]])
    f = Finding("wb3 (raw)", "repeated", "12 rows repeat", 12, 400, tuple(map(tuple, spans[:2])), "wb3", True, all_spans=spans)
    assert f.as_dict() == {"stream": "wb3 (raw)", "check": "repeated", "message": "12 rows repeat", "count": 12, "n_samples": 400,
                           "spans_s": [[1.0, 2.0], [3.0, 3.5]], "clock": "wb3", "maskable": True, "masked": False}
    assert f.line() == "wb3 (raw): repeated: 12 rows repeat; 3 span(s), the first at 1.000-2.000 s [maskable]"
    masked = dataclasses.replace(f, masked=True, all_spans=None)
    assert masked.line() == "wb3 (raw): repeated: 12 rows repeat; 2 span(s), the first at 1.000-2.000 s [masked]"
    plain = Finding("reference", "gap", "1 gap(s)", 1, 400)
    assert plain.line() == "reference: gap: 1 gap(s)"


def test_a_finding_of_spans_counts_the_reference_samples_in_them():
    from imubench.health import finding_of_spans

    ref = _turning_reference()  # 100 Hz
    f = finding_of_spans("wb3", "magnetic_disturbance", "the field is disturbed", np.array([[2.0, 3.0], [5.0, 5.5]]), ref)
    assert f.count == 101 + 51 and f.n_samples == len(ref)
    assert f.message == "the field is disturbed (2 span(s), 1.5 s)"
    assert f.clock == "ref" and f.maskable and not f.masked and f.spans_s == ((2.0, 3.0), (5.0, 5.5))


def test_a_check_of_unknown_kinds_is_refused_naming_them():
    from imubench.core.errors import ImubenchError
    from imubench.health import Check

    with pytest.raises(ImubenchError, match=r"check 'mine': kinds \['raw', 'frames'\]: expected some of \['raw', 'attitude', 'reference', 'alignment'\]"):
        Check(id="mine",
              kinds=("raw", "frames"),
              run=lambda t: [])
    with pytest.raises(ImubenchError, match=r"check 'none': kinds \[\]"):
        Check(id="none",
              kinds=(),
              run=lambda t: [])
    assert Check(id="fine",
                 kinds=("raw", "alignment"),
                 run=lambda t: []).kinds == ("raw", "alignment")


def test_an_alignment_check_is_made_of_its_key_stream_and_message():
    """:func:`~imubench.health.checks._alignment_spans` builds the alignment checks: the device's name in the stream, its
    message with the spans' count and length, spans of the reference's clock."""
    run = hc._alignment_spans("my_spans_s", "{name} (raw)", "my_check", "something")
    ref = _turning_reference()
    (found,) = run(Target("alignment", "x", {"my_spans_s": [[1.0, 1.5]]}, ref, "wb3"))
    assert (found.stream, found.check, found.message) == ("wb3 (raw)", "my_check", "something (1 span(s), 0.5 s)")
    assert found.count == 51 and found.clock == "ref" and found.maskable
    assert run(Target("alignment", "x", {}, ref, "wb3")) == [] and run(Target("alignment", "x", {"my_spans_s": None}, ref, "wb3")) == []
