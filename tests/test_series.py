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
