"""The numpy Gaussian smoother against scipy.ndimage."""

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d

from imubench.core.errors import ImubenchError
from imubench.core.filters import gaussian_smooth, smooth_known


@pytest.mark.parametrize("mode", ["constant", "nearest"])
@pytest.mark.parametrize("sigma", [0.3, 1.0, 4.9, 14.3, 60.0])
def test_gaussian_smooth_equals_scipy(rng, mode, sigma):
    x = np.cumsum(rng.normal(size=(500, 3)), axis=0)
    for axis in (0, 1):
        np.testing.assert_allclose(gaussian_smooth(x, sigma, axis=axis, mode=mode),
                                   gaussian_filter1d(x, sigma, axis=axis, mode=mode), rtol=0, atol=1e-11)
    short = x[:7, 0]  # shorter than the kernel
    np.testing.assert_allclose(gaussian_smooth(short, sigma, mode=mode), gaussian_filter1d(short, sigma, mode=mode), atol=1e-12)


def test_gaussian_smooth_refuses_what_it_cannot_do():
    with pytest.raises(ImubenchError, match="positive"):
        gaussian_smooth(np.ones(5), 0.0)
    with pytest.raises(ImubenchError, match="mode"):
        gaussian_smooth(np.ones(5), 1.0, mode="reflect")


def test_runs_are_the_true_stretches_of_a_flag():
    from imubench.core.filters import runs

    flag = np.array([1, 1, 0, 1, 0, 0, 1, 1, 1], dtype=bool)
    np.testing.assert_array_equal(runs(flag), [[0, 2], [3, 4], [6, 9]])
    np.testing.assert_array_equal(runs(flag, 2), [[0, 2], [6, 9]])
    assert runs(np.zeros(5, dtype=bool)).shape == (0, 2)


def test_smooth_known_renormalises_over_known_samples_and_says_where_it_cannot(rng):
    """A smoothing over the known samples only (the vertical's positions and accelerations, the field check's positions):
    a constant signal whose unknown samples hold garbage stays the constant wherever the result is finite, is NaN
    across a gap and at the ends (beyond them nothing is known), and equals gaussian_smooth where everything is known."""
    x = np.column_stack([np.full(400, 2.5), np.linspace(0.0, 1.0, 400)])
    known = np.ones(400, dtype=bool)
    known[150:190] = False
    garbage = x.copy()
    garbage[~known] = rng.normal(0.0, 1e3, (int((~known).sum()), 2))
    out = smooth_known(garbage, known, 6.0)
    finite = np.isfinite(out).all(axis=1)
    assert not finite[150:190].any() and not finite[0] and not finite[-1] and finite[30:130].all() and finite[210:370].all()
    np.testing.assert_allclose(out[finite, 0], 2.5, rtol=1e-12)
    every = smooth_known(x, np.ones(400, dtype=bool), 6.0)
    inner = slice(30, 370)  # away from the ends, where the zero padding is renormalised away
    np.testing.assert_allclose(every[inner], gaussian_smooth(x, 6.0)[inner], rtol=1e-12)
