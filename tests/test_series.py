import numpy as np
import pytest

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries, Recording

G = np.tile([0.0, 0.0, 9.81], (5, 1))
W = np.zeros((5, 3))
T = np.arange(5) * 0.01
Q = np.tile([1.0, 0, 0, 0], (5, 1))


def test_attitude_is_frozen_and_continuous():
    q = Q.copy()
    q[2] *= -1
    s = AttitudeSeries(T, q, "world", "body")
    assert (s.q_wxyz[:, 0] > 0).all()
    with pytest.raises(ValueError):
        s.q_wxyz[0, 0] = 2.0
    q[0, 0] = 5.0  # the caller's array is copied
    assert s.q_wxyz[0, 0] == 1.0


@pytest.mark.parametrize(
    "t, match",
    [
        ([0, 0.01, 0.01, 0.03, 0.04], "sample 2: expected strictly increasing timestamps, got duplicated"),
        ([0, 0.02, 0.01, 0.03, 0.04], "sample 2: expected strictly increasing timestamps, got decreasing"),
        ([0, np.nan, 0.02, 0.03, 0.04], "sample 1: expected a finite timestamp"),
    ],
)
def test_bad_timestamps_name_the_sample(t, match):
    with pytest.raises(ImubenchError, match=match):
        AttitudeSeries(np.array(t), Q, "w", "b", source="x")


def test_zero_norm_quaternion_names_the_sample():
    q = Q.copy()
    q[3] = 0
    with pytest.raises(ImubenchError, match="x: sample 3: expected a unit quaternion"):
        AttitudeSeries(T, q, "w", "b", source="x")


def test_imu_unit_checks():
    ImuSeries(T, W, G, np.tile([20.0, 0, -40.0], (5, 1)))
    with pytest.raises(ImubenchError, match="g given"):
        ImuSeries(T, W, G / 9.81)
    with pytest.raises(ImubenchError, match=r"deg/s given\?\), sample 0|within \+-100"):
        ImuSeries(T, W + [0, 0, 300.0], G)
    with pytest.raises(ImubenchError, match="microtesla"):
        ImuSeries(T, W, G, np.tile([0.2, 0, -0.4], (5, 1)))
    with pytest.raises(ImubenchError, match=r"shape \(5, 3\)"):
        ImuSeries(T, W[:, :2], G)


def test_markers_gaps_and_units():
    pos = np.random.default_rng(0).normal(size=(5, 2, 3))
    pos[1, 0] = np.nan
    m = MarkerSeries(T, pos, ("A", "B"))
    assert m.visible.tolist()[1] == [False, True]
    partial = pos.copy()
    partial[2, 1, 0] = np.nan
    with pytest.raises(ImubenchError, match="sample 2.*only some coordinates"):
        MarkerSeries(T, partial, ("A", "B"))
    with pytest.raises(ImubenchError, match="millimetres"):
        MarkerSeries(T, pos * 1000 + 500, ("A", "B"))
    with pytest.raises(ImubenchError, match="unique"):
        MarkerSeries(T, pos, ("A", "A"))
    with pytest.raises(ImubenchError, match="no marker 'C'"):
        m.index("C")


def test_recording_pick():
    att = AttitudeSeries(T, Q, "w", "b")
    imu = ImuSeries(T, W, G)
    rec = Recording({"att": att, "imu": imu})
    assert rec.pick(AttitudeSeries) is att
    assert rec.pick(ImuSeries, "imu") is imu
    with pytest.raises(ImubenchError, match="is a ImuSeries"):
        rec.pick(AttitudeSeries, "imu")
    two = Recording({"a": att, "b": att})
    with pytest.raises(ImubenchError, match="FILE#STREAM"):
        two.pick(AttitudeSeries)


def _imu(n=20, acc_norm=9.81, mag=None, **kw):
    t = np.arange(n) * 0.01
    return ImuSeries(t, np.zeros((n, 3)), np.tile([0.0, 0.0, acc_norm], (n, 1)), mag, **kw)


@pytest.mark.parametrize(("acc", "ok"), [(3.0, True), (2.99, False)])
def test_the_accelerometers_unit_check_is_at_three_metres_per_second_squared(acc, ok):
    if ok:
        assert _imu(acc_norm=acc).acc_m_s2[0, 2] == 3.0
    else:
        with pytest.raises(ImubenchError, match=r"imu.csv: median accelerometer norm is 2.99: expected m/s\^2"):
            _imu(acc_norm=acc, source="imu.csv")


@pytest.mark.parametrize(("norm", "ok"), [(2.0, True), (1.99, False), (2000.0, True), (2001.0, False)])
def test_the_magnetometers_unit_check_is_two_to_two_thousand_microtesla(norm, ok):
    mag = np.tile([0.0, norm, 0.0], (20, 1))
    if ok:
        assert _imu(mag=mag).mag_units == "uT"
    else:
        with pytest.raises(ImubenchError, match="median magnetometer norm is .*: expected microtesla") as info:
            _imu(mag=mag)
        assert info.value.option == "mag_units"


@pytest.mark.parametrize(("column", "limit"), [("gyr", 100.0), ("acc", 5000.0), ("mag", 1e5)])
def test_each_sensor_is_refused_just_past_its_limit_naming_the_sample(column, limit):
    n = 20
    t = np.arange(n) * 0.01
    arrays = {"gyr": np.zeros((n, 3)), "acc": np.tile([0.0, 0.0, 9.81], (n, 1)), "mag": np.tile([20.0, 0.0, -40.0], (n, 1))}
    arrays[column][7, 1] = limit
    ImuSeries(t, arrays["gyr"], arrays["acc"], arrays["mag"])  # at the limit: taken
    arrays[column][7, 1] = limit * 1.001
    with pytest.raises(ImubenchError, match=f"sample 7: expected .* within \\+-{limit:g}"):
        ImuSeries(t, arrays["gyr"], arrays["acc"], arrays["mag"])
    arrays[column][7, 1] = np.nan
    with pytest.raises(ImubenchError, match="sample 7: expected finite"):
        ImuSeries(t, arrays["gyr"], arrays["acc"], arrays["mag"])


def test_a_magnetometer_in_arbitrary_units_is_scaled_to_a_nominal_field_and_says_so():
    from imubench.core.series import NOMINAL_FIELD_UT

    mag = np.tile([0.0, 3.0, -4.0], (20, 1))  # norm 5: counts
    imu = _imu(mag=mag, mag_units="arbitrary")
    assert imu.mag_units == "nominal" and NOMINAL_FIELD_UT == 50.0
    np.testing.assert_allclose(np.linalg.norm(imu.mag_uT, axis=1), 50.0)
    np.testing.assert_allclose(imu.mag_uT[0], [0.0, 30.0, -40.0])
    again = imu.window(2, 10)  # a window of it keeps the scaled values (no second scaling)
    assert again.mag_units == "nominal" and len(again) == 8
    np.testing.assert_allclose(again.mag_uT, imu.mag_uT[2:10])
    with pytest.raises(ImubenchError, match="median norm is 0"):
        _imu(mag=np.zeros((20, 3)), mag_units="arbitrary")
    with pytest.raises(ImubenchError, match="magnetometer units: expected one of uT, arbitrary, got 'gauss'"):
        _imu(mag=mag, mag_units="gauss")
    assert _imu().mag_units == "uT" and not _imu().has_mag and _imu(mag=mag * 10).has_mag


def test_a_window_is_the_samples_it_names_with_the_series_names():
    rng = np.random.default_rng(2)
    n = 30
    imu = ImuSeries(np.arange(n) * 0.01 + 1.0, rng.normal(0, 0.1, (n, 3)), rng.normal(0, 0.1, (n, 3)) + [0, 0, 9.81],
                    rng.normal(0, 1, (n, 3)) + [20.0, 0, -40.0], frame="wb3_sensor", source="wb3.csv", clock="wb3")
    w = imu.window(5, 17)
    np.testing.assert_array_equal(w.t_s, imu.t_s[5:17])
    np.testing.assert_array_equal(w.gyr_rad_s, imu.gyr_rad_s[5:17])
    np.testing.assert_array_equal(w.acc_m_s2, imu.acc_m_s2[5:17])
    np.testing.assert_array_equal(w.mag_uT, imu.mag_uT[5:17])
    assert (w.frame, w.source, w.clock, w.mag_units) == ("wb3_sensor", "wb3.csv", "wb3", "uT")
    assert _imu().window(0, 5).mag_uT is None
    for arr in (imu.t_s, imu.gyr_rad_s, imu.acc_m_s2, imu.mag_uT):
        assert not arr.flags.writeable


def _full_attitude(n=12):
    rng = np.random.default_rng(5)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    cov = np.tile(np.eye(3) * 1e-4, (n, 1, 1)) * (1 + np.arange(n))[:, None, None]
    pos = rng.normal(size=(n, 3))
    pos[3] = np.nan
    return AttitudeSeries(np.arange(n) * 0.1, q, "w", "b", source="att.csv", clock="c", gap_t_s=[0.35, 0.85],
                          masks={"movement": np.arange(n) % 2 == 0, "other": np.arange(n) > 8}, positions_m=pos, cov_rad2=cov)


def test_a_subset_keeps_what_each_sample_carries_and_the_series_names():
    s = _full_attitude()
    keep = np.array([True, False, True, True, False, False, True, True, True, False, True, True])
    sub = s.subset(keep)
    np.testing.assert_array_equal(sub.t_s, s.t_s[keep])
    np.testing.assert_allclose(np.abs(np.sum(sub.q_wxyz * s.q_wxyz[keep], axis=1)), 1.0, atol=1e-12)  # the same rotations (signs made continuous again)
    np.testing.assert_array_equal(sub.positions_m, s.positions_m[keep])
    np.testing.assert_array_equal(sub.cov_rad2, s.cov_rad2[keep])
    assert {k: v.tolist() for k, v in sub.masks.items()} == {k: v[keep].tolist() for k, v in s.masks.items()}
    np.testing.assert_array_equal(sub.gap_t_s, s.gap_t_s)
    assert (sub.parent, sub.child, sub.source, sub.clock) == ("w", "b", "att.csv", "c")
    bare = AttitudeSeries(np.arange(4) * 0.1, np.tile([1.0, 0, 0, 0], (4, 1)), "w", "b").subset(np.array([True, False, True, True]))
    assert bare.positions_m is None and bare.cov_rad2 is None and dict(bare.masks) == {}


def test_an_attitudes_positions_and_covariances_are_checked_naming_the_sample():
    t, q = np.arange(5) * 0.1, np.tile([1.0, 0, 0, 0], (5, 1))
    with pytest.raises(ImubenchError, match=r"att.csv: expected positions of shape \(5, 3\), got \(4, 3\)"):
        AttitudeSeries(t, q, "w", "b", source="att.csv", positions_m=np.zeros((4, 3)))
    pos = np.zeros((5, 3))
    pos[2, 1] = np.inf
    with pytest.raises(ImubenchError, match="sample 2: expected finite positions") as info:
        AttitudeSeries(t, q, "w", "b", source="att.csv", positions_m=pos)
    assert info.value.sample == 2
    with pytest.raises(ImubenchError, match=r"covariances of shape \(5, 3, 3\), got \(5, 3\)"):
        AttitudeSeries(t, q, "w", "b", cov_rad2=np.zeros((5, 3)))
    cov = np.zeros((5, 3, 3))
    cov[4, 0, 2] = np.nan
    with pytest.raises(ImubenchError, match="expected finite attitude covariances") as info:
        AttitudeSeries(t, q, "w", "b", cov_rad2=cov)
    assert info.value.sample == 4
    as32 = AttitudeSeries(t, q, "w", "b", cov_rad2=np.zeros((5, 3, 3), dtype=np.float32))
    assert as32.cov_rad2.dtype == np.float32 and not as32.cov_rad2.flags.writeable
    ints = AttitudeSeries(t, q, "w", "b", cov_rad2=np.zeros((5, 3, 3), dtype=int))
    assert ints.cov_rad2.dtype == np.float64
    mine = np.zeros((5, 3, 3))
    owned = AttitudeSeries(t, q, "w", "b", cov_rad2=mine)
    assert owned.cov_rad2 is mine and not mine.flags.writeable  # an estimator's fresh array: frozen where it is
    base = np.zeros((10, 3, 3))
    view = AttitudeSeries(t, q, "w", "b", cov_rad2=base[:5])
    assert view.cov_rad2 is not base[:5] and base.flags.writeable  # a view of another array: copied, the other left alone
    with pytest.raises(ImubenchError, match="mask 'm' to be a boolean vector of length 5, got int64"):
        AttitudeSeries(t, q, "w", "b", masks={"m": np.arange(5)})


def test_a_recording_holds_series_only_and_picks_by_name_or_the_only_one_of_a_kind():
    att = AttitudeSeries(T, Q, "w", "b")
    imu = ImuSeries(T, W, G)
    with pytest.raises(ImubenchError, match="^rec.h5: expected at least one stream$"):
        Recording({}, source="rec.h5")
    with pytest.raises(ImubenchError, match="^rec.h5: stream 'x' is a list, not a series$"):
        Recording({"att": att, "x": [1, 2]}, source="rec.h5")
    streams = {"att": att, "imu": imu}
    meta = {"rate_hz": 100.0}
    rec = Recording(streams, metadata=meta, source="rec.h5")
    streams["more"] = att
    meta["rate_hz"] = 1.0
    assert list(rec.streams) == ["att", "imu"] and rec.metadata["rate_hz"] == 100.0  # copies, read-only
    with pytest.raises(TypeError):
        rec.streams["x"] = att
    assert rec.of_type(ImuSeries) == {"imu": imu} and rec.of_type(MarkerSeries) == {}
    assert rec.pick(ImuSeries) is imu and rec.pick(AttitudeSeries, "att") is att
    with pytest.raises(ImubenchError, match=r"^rec.h5: no stream 'opt': the streams are \['att', 'imu'\]$"):
        rec.pick(AttitudeSeries, "opt")
    with pytest.raises(ImubenchError, match="^rec.h5: stream 'imu' is a ImuSeries, expected a AttitudeSeries$"):
        rec.pick(AttitudeSeries, "imu")
    with pytest.raises(ImubenchError, match=r"expected exactly one MarkerSeries stream, the streams are \{'att': 'AttitudeSeries', "
                                            r"'imu': 'ImuSeries'\}: name one as FILE#STREAM"):
        rec.pick(MarkerSeries)


def test_marker_series_refusals_name_the_sample_and_the_marker_and_the_unit_check_is_at_100():
    t = np.arange(4) * 0.01
    pos = np.zeros((4, 2, 3)) + 0.5
    with pytest.raises(ImubenchError, match=r"^m.csv: expected marker positions of shape \(4, 2, 3\), got \(4, 3, 3\)$"):
        MarkerSeries(t, np.zeros((4, 3, 3)), ("A", "B"), source="m.csv")
    with pytest.raises(ImubenchError, match=r"unique, non-empty marker names, got \['A', ''\]"):
        MarkerSeries(t, pos, ("A", ""))
    inf = pos.copy()
    inf[2, 1, 2] = np.inf
    with pytest.raises(ImubenchError, match="sample 2: expected finite marker positions") as info:
        MarkerSeries(t, inf, ("A", "B"))
    assert info.value.sample == 2
    part = pos.copy()
    part[3, 1, 0] = np.nan
    with pytest.raises(ImubenchError, match="sample 3: marker 'B' has only some coordinates missing"):
        MarkerSeries(t, part, ("A", "B"))
    assert MarkerSeries(t, pos * 200, ("A", "B")).positions_m[0, 0, 0] == 100.0  # a median of 100 m: still metres
    with pytest.raises(ImubenchError, match="median marker coordinate is 100.5: expected metres"):
        MarkerSeries(t, pos * 201, ("A", "B"))
    gaps = pos.copy()
    gaps[:, 0] = np.nan  # a marker never seen: the others decide the units
    m = MarkerSeries(t, gaps, (1, "B"))
    assert m.names == ("1", "B") and m.visible[:, 0].tolist() == [False] * 4 and len(m) == 4
    assert not m.positions_m.flags.writeable
    with pytest.raises(ImubenchError, match=r"no marker 'C': the markers are \['1', 'B'\]"):
        m.index("C")
    assert m.index("B") == 1
