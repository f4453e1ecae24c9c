import numpy as np
import pytest
from conftest import random_quats

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.resample import slerp
from imubench.core.series import AttitudeSeries


def constant_rate(t, q0, w):
    return rot.multiply(q0, rot.from_rotvec(np.asarray(t)[:, None] * w))


def test_slerp_is_exact_for_constant_rate_from_irregular_input(rng):
    q0 = random_quats(rng, 1)[0]
    w = np.array([1.0, -2.0, 3.0])
    t_src = np.cumsum(rng.uniform(0.01, 0.05, 300))  # irregular, like the InertiaCube3
    src = AttitudeSeries(t_src, constant_rate(t_src, q0, w), "earth", "sensor")
    t_new = np.arange(t_src[0] - 0.5, t_src[-1] + 0.5, 0.01)
    res = slerp(src, t_new)
    inside = (t_new >= t_src[0]) & (t_new <= t_src[-1])
    assert res.n_outside == int((~inside).sum()) > 0
    assert res.n_in_gaps == 0
    np.testing.assert_array_equal(res.keep, inside)
    err = rot.angle_between(res.series.q_wxyz, constant_rate(t_new[inside], q0, w))
    assert err.max() < 1e-9
    assert (res.series.parent, res.series.child) == ("earth", "sensor")


def test_slerp_does_not_interpolate_across_gaps_or_long_intervals():
    t = np.array([0.0, 0.1, 0.2, 1.2, 1.3])
    q = rot.from_rotvec(np.column_stack([t, 0 * t, 0 * t]))
    src = AttitudeSeries(t, q, "a", "b", gap_t_s=[0.15])
    t_new = np.arange(0.0, 1.31, 0.05)
    res = slerp(src, t_new, max_interval_s=0.5)
    dropped = t_new[~res.keep]
    # (0.1, 0.2) holds a gap; (0.2, 1.2) is longer than 0.5 s; sample times themselves stay
    assert np.all(((dropped > 0.1) & (dropped < 0.2)) | ((dropped > 0.2) & (dropped < 1.2)))
    assert res.n_in_gaps == len(dropped)
    assert np.isclose(res.series.t_s, 0.2).any() and np.isclose(res.series.t_s, 1.2).any()


def test_slerp_without_overlap_is_an_error():
    src = AttitudeSeries([0.0, 1.0], [[1.0, 0, 0, 0]] * 2, "a", "b", source="dev.csv")
    with pytest.raises(ImubenchError, match="dev.csv: .*do not overlap"):
        slerp(src, np.array([5.0, 6.0]))


def test_slerp_takes_the_short_way_across_the_sign_flip():
    q = np.array([[np.cos(1.5), 0, 0, np.sin(1.5)], [-np.cos(1.6), 0, 0, -np.sin(1.6)]])  # 171.9 and 183.3 deg
    src = AttitudeSeries([0.0, 1.0], q, "a", "b")
    mid = slerp(src, [0.5]).series.q_wxyz[0]
    assert np.isclose(rot.angle_between(mid[None], rot.from_rotvec([[0, 0, 3.1]]))[0], 0.0, atol=1e-9)


def test_interpolant_gives_slerps_values_and_its_derivative(rng):
    """The prepared interpolant is SLERP (to the last bit, before normalisation), knows the same samples, and its rate is the
    derivative of the attitude (a central difference inside an interval)."""
    from imubench.core.resample import Interpolant, known_at

    t = np.cumsum(rng.uniform(0.004, 0.03, 400))
    q = rot.continuous(rot.from_rotvec(np.cumsum(rng.normal(0, 0.05, (400, 3)), axis=0)))
    src = AttitudeSeries(t, q, "a", "b", gap_t_s=[t[100] + 1e-4, t[250] + 1e-4])
    t_new = np.sort(rng.uniform(t[0] - 0.3, t[-1] + 0.3, 3000))
    res = slerp(src, t_new, max_interval_s=0.025)
    np.testing.assert_array_equal(known_at(src, t_new, max_interval_s=0.025), res.keep)
    interp = Interpolant(src, 0.025)
    q_i, known, rate = interp.at(t_new[::-1])  # any order
    np.testing.assert_array_equal(known[::-1], res.keep)
    np.testing.assert_allclose(q_i[::-1][res.keep], res.series.q_wxyz, rtol=0, atol=1e-15)  # slerp's series renormalises
    h = 1e-7
    inner = t_new[res.keep]
    inner = inner[(np.searchsorted(t, inner - h) == np.searchsorted(t, inner + h))]  # away from sample times
    qa, _, w = interp.at(inner)
    qm, _, _ = interp.at(inner - h)
    qp, _, _ = interp.at(inner + h)
    numeric = rot.to_rotvec(rot.multiply(rot.conjugate(qm), qp)) / (2 * h)
    np.testing.assert_allclose(w, numeric, atol=1e-5)


def _gappy_source(rng):
    """A source with irregular stamps, a recorded gap (0.3 s, strictly inside an interval), a gap stamped on a sample
    (0.5 s: it forbids neither neighbour) and a 0.6 s hole."""
    t = np.array([0.0, 0.1, 0.2, 0.35, 0.5, 0.6, 1.2, 1.3, 1.45, 1.5])
    return AttitudeSeries(t, random_quats(rng, len(t)), "earth", "imu", source="src.csv", clock="dev", gap_t_s=[0.3, 0.5])


def test_slerp_counts_and_keeps_exactly_what_its_rule_says(rng):
    src = _gappy_source(rng)
    t_new = np.array([-0.1, 0.0, 0.05, 0.2, 0.25, 0.35, 0.4, 0.55, 0.6, 0.9, 1.2, 1.4, 1.5, 1.6])
    res = slerp(src, t_new, max_interval_s=0.5)
    # outside: -0.1, 1.6; the gap at 0.3 forbids (0.2, 0.35) strictly inside: 0.25; the 0.6 s hole: 0.9; 0.5 forbids nothing
    assert res.keep.tolist() == [False, True, True, True, False, True, True, True, True, False, True, True, True, False]
    assert (res.n_outside, res.n_in_gaps) == (2, 2)
    np.testing.assert_array_equal(res.series.t_s, t_new[res.keep])
    on_samples = np.isin(t_new[res.keep], src.t_s)
    np.testing.assert_allclose(np.abs(np.sum(res.series.q_wxyz[on_samples] * src.q_wxyz[np.isin(src.t_s, t_new)], axis=1)), 1.0,
                               atol=1e-12)  # a requested time on a sample is that sample
    assert (res.series.parent, res.series.child, res.series.source, res.series.clock) == ("earth", "imu", "src.csv", "dev")
    np.testing.assert_array_equal(res.series.gap_t_s, src.gap_t_s)
    mid = slerp(src, [0.05]).series.q_wxyz[0]  # halfway: the half rotation of the interval from its first sample
    half = rot.multiply(src.q_wxyz[0], rot.from_rotvec(0.5 * rot.to_rotvec(rot.multiply(rot.conjugate(src.q_wxyz[0]), src.q_wxyz[1]))))
    assert rot.angle_between(mid[None], half[None])[0] < 1e-12
    with pytest.raises(ImubenchError, match="max_interval_s must be positive"):
        slerp(src, t_new, max_interval_s=0.0)


def test_known_at_is_slerps_keep_without_interpolating(rng):
    from imubench.core.resample import known_at

    src = _gappy_source(rng)
    t_new = np.sort(np.concatenate([rng.uniform(-0.2, 1.7, 300), src.t_s]))
    for limit in (None, 0.5, 0.12):
        np.testing.assert_array_equal(known_at(src, t_new, max_interval_s=limit), slerp(src, t_new, max_interval_s=limit).keep)
    one = AttitudeSeries([1.0], [[1.0, 0.0, 0.0, 0.0]], "a", "b")
    assert known_at(one, [0.5, 1.0, 1.5]).tolist() == [False, True, False]
    res = slerp(one, [0.5, 1.0, 1.5])
    assert res.keep.tolist() == [False, True, False] and res.n_outside == 2 and res.series.q_wxyz.tolist() == [[1.0, 0.0, 0.0, 0.0]]


def test_slerp_or_nan_gives_slerp_where_known_nan_elsewhere_and_repeats_repeated_times(rng):
    from imubench.core.resample import slerp_or_nan

    src = _gappy_source(rng)
    t = np.array([-0.1, 0.05, 0.05, 0.25, 0.4, 0.9, 1.4, 1.4, 2.0])
    out = slerp_or_nan(src, t, 0.5)
    nan_rows = np.isnan(out).all(axis=1)
    assert nan_rows.tolist() == [True, False, False, True, False, True, False, False, True]
    assert not np.isnan(out[~nan_rows]).any()
    expected = slerp(src, [0.05, 0.4, 1.4], max_interval_s=0.5).series.q_wxyz
    np.testing.assert_array_equal(out[[1, 4, 6]], expected)
    np.testing.assert_array_equal(out[6], out[7])
    np.testing.assert_array_equal(out[1], out[2])
    assert np.isnan(slerp_or_nan(src, np.array([3.0, 4.0]), 0.5)).all()  # nothing inside: NaN, not an error


def test_positions_are_linear_between_known_ones_and_nan_outside():
    from imubench.core.resample import positions_at

    t = np.arange(20) * 0.1
    pos = np.column_stack([t, 2 * t, -t]) + 1.0
    pos[5] = np.nan  # a lost frame: interpolated over
    ref = AttitudeSeries(t, np.tile([1.0, 0.0, 0.0, 0.0], (20, 1)), "w", "b", positions_m=pos)
    got = positions_at(ref, np.array([-0.05, 0.0, 0.45, 0.5, 0.55, 1.9, 1.95]))
    assert np.isnan(got[[0, 6]]).all()
    np.testing.assert_allclose(got[1:6], np.column_stack([[0.0, 0.45, 0.5, 0.55, 1.9]] * 1)[:, [0, 0, 0]] * [1, 2, -1] + 1.0, atol=1e-12)
    assert positions_at(AttitudeSeries(t, ref.q_wxyz, "w", "b"), [0.5]) is None
    few = pos.copy()
    few[:11] = np.nan  # 9 known: too few to say
    assert positions_at(AttitudeSeries(t, ref.q_wxyz, "w", "b", positions_m=few), [1.5]) is None
    few[1] = pos[1]  # 10 known
    assert positions_at(AttitudeSeries(t, ref.q_wxyz, "w", "b", positions_m=few), [1.5]) is not None


def test_bracket_finds_the_interval_and_its_fraction_at_every_edge():
    from imubench.core.resample import bracket

    t_src = np.array([0.0, 1.0, 3.0])
    idx, frac = bracket(t_src, np.array([-1.0, 0.0, 0.5, 1.0, 2.5, 3.0, 4.0]))
    assert idx.tolist() == [0, 0, 0, 1, 1, 1, 1]
    np.testing.assert_allclose(frac, [0.0, 0.0, 0.5, 0.0, 0.75, 1.0, 1.0])


def test_an_interpolant_needs_two_samples_and_holds_the_identity_where_unknown(rng):
    from imubench.core.resample import Interpolant

    with pytest.raises(ImubenchError, match="at least 2 samples"):
        Interpolant(AttitudeSeries([0.0], [[1.0, 0.0, 0.0, 0.0]], "a", "b"))
    src = _gappy_source(rng)
    q, known, rate = Interpolant(src, 0.5).at(np.array([-1.0, 0.25, 0.9, 0.05]))
    assert known.tolist() == [False, False, False, True]
    np.testing.assert_array_equal(q[:3], np.tile([1.0, 0.0, 0.0, 0.0], (3, 1)))
    np.testing.assert_array_equal(rate[:3], 0.0)
    w = rot.to_rotvec(rot.multiply(rot.conjugate(src.q_wxyz[0]), src.q_wxyz[1])) / 0.1
    np.testing.assert_allclose(rate[3], w, rtol=1e-12)


def test_the_edges_are_known_and_errors_name_the_series_and_its_span(rng):
    """A time on the first or the last sample is known to every interpolator, a time on a sample beside a long hole
    too; a two-sample series interpolates; the errors name the file, the requested times and the span."""
    from imubench.core.resample import Interpolant, slerp_or_nan

    src = _gappy_source(rng)
    edges = np.array([0.0, 0.6, 1.2, 1.5])  # 0.6 and 1.2 bound the 0.6 s hole
    assert not np.isnan(slerp_or_nan(src, edges, 0.5)).any()
    q, known, _ = Interpolant(src, 0.5).at(edges)
    assert known.all()
    np.testing.assert_allclose(np.abs(np.sum(q * src.q_wxyz[[0, 5, 6, 9]], axis=1)), 1.0, atol=1e-12)
    two = AttitudeSeries([0.0, 1.0], random_quats(rng, 2), "a", "b")
    assert Interpolant(two).at(np.array([0.5]))[1].all()
    with pytest.raises(ImubenchError, match=r"src\.csv: an attitude series needs at least 2 samples"):
        Interpolant(AttitudeSeries([0.0], [[1.0, 0.0, 0.0, 0.0]], "a", "b", source="src.csv"))
    with pytest.raises(ImubenchError, match=r"requested timestamps: sample 1: expected strictly increasing"):
        slerp(src, [0.5, 0.4])
    with pytest.raises(ImubenchError, match=r"src\.csv: no requested timestamp falls inside the series' time span \[0, 1\.5\] s"):
        slerp(src, [2.0, 3.0])
    exactly = AttitudeSeries([0.0, 0.5, 1.0], random_quats(rng, 3), "a", "b")
    assert slerp(exactly, [0.25, 0.75], max_interval_s=0.5).keep.all()  # an interval as long as the limit is interpolated
