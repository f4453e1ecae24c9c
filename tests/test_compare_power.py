"""The paired test's block: Politis and White's rule against its AR(1) limit, and what compare's block is made of."""

import numpy as np
import pytest

from imubench.core.intervals import optimal_block
from imubench.measures.metrics import paired_block


def _ar1(phi, n, seed):
    e = np.random.default_rng(seed).normal(size=n)
    x = np.empty(n)
    x[0] = e[0] / np.sqrt(1.0 - phi**2)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    return x


@pytest.mark.parametrize("phi", [0.5, 0.8, 0.9])
def test_the_block_lands_on_the_ar1_limit_of_politis_and_whites_rule(phi):
    """(3/2 (2 phi / (1 - phi^2))^2)^(1/3) n^(1/3): the mean of ten series of 20,000 samples within 12 % of it (a
    block twice or half as long is far outside)."""
    n = 20_000
    limit = (1.5 * (2.0 * phi / (1.0 - phi**2)) ** 2) ** (1.0 / 3.0) * n ** (1.0 / 3.0)
    found = np.mean([optimal_block(_ar1(phi, n, seed)) for seed in range(10)])
    assert found == pytest.approx(limit, rel=0.12)


def test_a_series_without_correlation_gets_blocks_of_about_one_sample_and_a_long_memory_one_the_cap():
    n = 10_000
    assert optimal_block(np.random.default_rng(1).normal(size=n)) < 3.0
    walk = np.cumsum(np.random.default_rng(2).normal(size=n))  # a random walk: no block is long enough
    cap = np.ceil(min(3.0 * np.sqrt(n), n / 3.0))
    assert 0.9 * cap <= optimal_block(walk) <= cap
    assert optimal_block(np.ones(50)) == 1.0 and optimal_block(np.arange(5.0)) == 1.0


def test_compares_block_is_a_tenth_of_the_samples_and_at_least_a_second():
    assert paired_block(np.arange(6000) / 100.0) == 600
    assert paired_block(np.arange(500) / 100.0) == 100


@pytest.mark.parametrize("dof", [1, 2, 3, 4, 9, 10, 29, 30, 199, 1000])
def test_the_t_quantile_equals_scipys(dof):
    """The closed-form t quantile against scipy.special.stdtrit, at the levels the intervals take and far in the tail."""
    from scipy.special import stdtrit

    from imubench.core.intervals import t_quantile

    for p in (0.5, 0.6, 0.8, 0.95, 0.975, 0.995, 0.9999):
        assert t_quantile(dof, p) == pytest.approx(float(stdtrit(dof, p)), rel=1e-11, abs=1e-14)
    with pytest.raises(ValueError, match="dof"):
        t_quantile(0, 0.9)
    with pytest.raises(ValueError, match="p: expected"):
        t_quantile(dof, 1.0)
