"""The numpy Gaussian smoother against scipy.ndimage."""

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d

from imubench.core.errors import ImubenchError
from imubench.core.filters import gaussian_smooth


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
