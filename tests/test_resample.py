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
