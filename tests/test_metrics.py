import numpy as np
import pytest
from conftest import random_quats

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.measures import metrics


def test_heading_and_inclination_split(rng):
    q_ref = random_quats(rng, 1000)
    about_z = rot.from_rotvec([[0, 0, np.radians(3.0)]])
    about_x = rot.from_rotvec([[np.radians(2.0), 0, 0]])
    # earth-frame errors: q_dev = q_err * q_ref
    e = metrics.broad_errors_rad(q_ref, rot.multiply(about_z, q_ref))
    np.testing.assert_allclose(np.degrees([e.total, e.heading]), 3.0, atol=1e-9)
    np.testing.assert_allclose(e.inclination, 0.0, atol=1e-9)
    e = metrics.broad_errors_rad(q_ref, rot.multiply(about_x, q_ref))
    np.testing.assert_allclose(np.degrees([e.total, e.inclination]), 2.0, atol=1e-9)
    np.testing.assert_allclose(e.heading, 0.0, atol=1e-9)


def test_metrics_ignore_quaternion_sign(rng):
    a, b = random_quats(rng, 500), random_quats(rng, 500)
    x = metrics.attitude_errors(a, b)
    y = metrics.attitude_errors(-a, b)
    assert x == y


def test_euler_errors_are_wrapped():
    ref = rot.from_euler_zyx([[179.0, 0, 0]], degrees=True)
    dev = rot.from_euler_zyx([[-179.0, 0, 0]], degrees=True)
    np.testing.assert_allclose(metrics.euler_errors_deg(ref, dev), [[0.0, 0.0, 2.0]], atol=1e-9)


def test_rms_roll_pitch_yaw_from_known_offsets(rng):
    n = 2000
    ypr = np.column_stack([rng.uniform(-150, 150, n), rng.uniform(-60, 60, n), rng.uniform(-150, 150, n)])
    noise = rng.normal(0, [1.0, 0.5, 2.0], (n, 3))  # yaw, pitch, roll errors in degrees
    res = metrics.attitude_errors(rot.from_euler_zyx(ypr, degrees=True), rot.from_euler_zyx(ypr + noise, degrees=True))
    assert res.rms_yaw_deg == pytest.approx(np.sqrt(np.mean(noise[:, 0] ** 2)), rel=1e-9)
    assert res.rms_pitch_deg == pytest.approx(np.sqrt(np.mean(noise[:, 1] ** 2)), rel=1e-9)
    assert res.rms_roll_deg == pytest.approx(np.sqrt(np.mean(noise[:, 2] ** 2)), rel=1e-9)
    assert res.n_samples == n


def test_mask_selects_samples(rng):
    a = random_quats(rng, 100)
    b = rot.multiply(rot.from_rotvec([[0, 0, 0.1]]), a)
    b[:50] = a[:50]
    mask = np.arange(100) >= 50
    assert metrics.attitude_errors(a, b, mask).total_rmse_deg == pytest.approx(np.degrees(0.1))
    with pytest.raises(ImubenchError, match="selects no sample"):
        metrics.attitude_errors(a, b, np.zeros(100, bool))


def test_bootstrap_over_alternatives_holds_their_spread():
    from imubench.measures.metrics import bootstrap_rms_ci

    rng = np.random.default_rng(0)
    e = rng.normal(0, 1, (2000, 2))
    lo1, hi1 = bootstrap_rms_ci(e, block=20, n_boot=500, seed=3)
    lo2, hi2 = bootstrap_rms_ci(e[None], block=20, n_boot=500, seed=3)  # one alternative: the same interval
    np.testing.assert_array_equal(lo1, lo2)
    np.testing.assert_array_equal(hi1, hi2)
    alts = np.stack([np.ones((500, 1)) * v for v in np.linspace(1.0, 3.0, 21)])  # alignments giving RMS 1 ... 3
    lo, hi = bootstrap_rms_ci(alts, block=10, n_boot=2000, seed=0)
    assert 1.0 <= lo[0] < 1.2 and 2.8 < hi[0] <= 3.0


def test_the_block_bootstrap_covers_a_known_rms_at_its_nominal_rate():
    """On a process with a known answer (AR(1) noise, correlation time 10 samples, RMS 1 by construction), the
    95 % interval of the RMS holds it on 90-97 % of 1,000 recordings (it gives 92.5 %; bench/results/known_answers.md
    measures it on more), enough to tell it from a 90 % interval printed as 95 % (87.2 % on the same recordings);
    resampling single samples, as if the errors were independent, would not (the interval is then far too narrow)."""
    from imubench.measures.known_answers import rms_interval

    assert 0.90 <= rms_interval(1000).fraction <= 0.97
    assert rms_interval(60, block=1).fraction < 0.6  # (single samples cost 100 times the draws)


def test_error_stats_are_evos_and_the_95th_percentile():
    """On 0, 1, ..., 100 deg every statistic is known by hand: a p95 read as p90 (90), a std with ddof=1, an RMS
    without its root are each caught."""
    from imubench.measures.metrics import ErrorStats

    s = ErrorStats.of(np.arange(101.0))
    assert s.p95 == pytest.approx(95.0) and s.median == pytest.approx(50.0)
    assert s.mean == pytest.approx(50.0) and s.std == pytest.approx(np.sqrt(850.0))  # ddof 0: (101^2 - 1) / 12
    assert s.rmse == pytest.approx(np.sqrt(np.sum(np.arange(101.0) ** 2) / 101)) and s.sse == pytest.approx(np.sum(np.arange(101.0) ** 2))
    assert (s.min, s.max) == (0.0, 100.0)


@pytest.mark.parametrize("level, tails", [(None, (0.025, 0.975)), (0.9, (0.05, 0.95)), (0.5, (0.25, 0.75))])
def test_the_bootstrap_interval_is_the_draws_quantiles_at_its_level(level, tails):
    """The interval printed as 95 % (the default, what every ``ci95`` field holds) is the draws' 2.5th and 97.5th
    percentiles, not the 5th and 95th: the coverage test below cannot tell 90 % from 95 % on 300 recordings, this can."""
    from imubench.measures.metrics import _block_rms_draws, bootstrap_rms_ci

    e = np.random.default_rng(4).normal(0.0, 1.0, (3000, 2))
    draws = _block_rms_draws(e, block=15, n_boot=800, seed=7)
    lo, hi = bootstrap_rms_ci(e, block=15, n_boot=800, seed=7, **({} if level is None else {"level": level}))
    np.testing.assert_allclose(lo, np.quantile(draws, tails[0], axis=0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(hi, np.quantile(draws, tails[1], axis=0), rtol=0, atol=1e-12)


def test_the_debiased_interval_covers_an_rms_that_an_uncertain_alignment_raises():
    """Per-sample error vectors whose true RMS is known, scored under an alignment off by a random offset (the
    scored RMS sits above the truth), with 20 alignments drawn from that offset's distribution: the debiased
    basic-bootstrap interval holds the truth on 90-100 % of 200 cases and always its own estimate, where the draws'
    percentile interval (all above the scored RMS) holds it on under half."""
    from imubench.measures.metrics import bootstrap_rms_ci, debiased_rms_ci

    rng = np.random.default_rng(0)
    debiased = percentile = inside = 0
    for k in range(200):
        v = rng.normal(0.0, 1.0, (400, 3))
        d0 = rng.normal(0.0, 0.7, 3)
        truth = np.sqrt(np.mean(np.sum(v**2, axis=1)))
        base = np.linalg.norm(v + d0, axis=1)[:, None]
        stack = np.stack([np.linalg.norm(v + d0 + rng.normal(0.0, 0.7, 3), axis=1)[:, None] for _ in range(20)])
        est, lo, hi = debiased_rms_ci(stack, base, block=10, n_boot=400, seed=k)
        plo, phi = bootstrap_rms_ci(stack, block=10, n_boot=400, seed=k)
        debiased += bool(lo[0] <= truth <= hi[0])
        percentile += bool(plo[0] <= truth <= phi[0])
        inside += bool(lo[0] <= est[0] <= hi[0])
    assert 180 <= debiased <= 200 and inside == 200 and percentile < 100
