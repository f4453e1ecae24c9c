"""The NEES of a stated attitude covariance: the metric on draws with a known covariance, the WB-3 EKF's covariance
mapped from its quaternion block (a filter whose model matches its data is consistent; one told its gyro is ten
times better than it is, overconfident), and the covariance carried through an alignment and a resampling."""

import numpy as np
import pytest
from conftest import random_quats

from imubench.core import rotations as rot
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.estimators import wb3 as W
from imubench.estimators.wb3_model import Wb3Params, attitude_covariance
from imubench.measures.known_answers import errors_with_covariance, random_covariances
from imubench.measures.metrics import attitude_errors, consistency, nees
from imubench.pipeline.score import score
from imubench.sync import Alignment

G = 9.81
FIELD_NWU = np.array([30.0, 0.0, -35.0])


def test_nees_of_draws_with_the_stated_covariance_is_three_and_its_interval_covers_it():
    # independent errors (a covariance per sample), and errors correlated over about 50 samples (nominal 95 %;
    # bench/results/known_answers.md measures it on more recordings); the verdict is "consistent" exactly when
    # the interval holds 3 (nees_interval raises otherwise)
    from imubench.measures.known_answers import nees_interval

    for case in ("independent", "correlated"):
        assert 0.91 <= nees_interval(200, case).fraction <= 0.99, case
    rng = np.random.default_rng(7)
    cov = random_covariances(rng, 20000)
    q_ref, q_dev = errors_with_covariance(rng, cov)
    values = nees(q_ref, q_dev, cov)
    c = consistency(values)
    assert abs(c.mean_nees - 3.0) < 0.1 and abs(c.fraction_outside - 0.05) < 0.01
    assert np.mean(values) == pytest.approx(c.mean_nees)


@pytest.mark.parametrize("factor, verdict", [(0.5, "overconfident"), (2.0, "conservative")])
def test_a_covariance_too_small_or_too_large_is_named(factor, verdict):
    rng = np.random.default_rng(3)
    cov = random_covariances(rng, 5000)
    q_ref, q_dev = errors_with_covariance(rng, cov)
    c = consistency(nees(q_ref, q_dev, cov * factor))
    assert c.verdict == verdict and c.mean_nees == pytest.approx(3.0 / factor, rel=0.1)


def matched_imu(rng, rate, seconds=60.0, hz=200.0, sg=0.005, sa_g=0.01, sm_ut=3.0):
    """A rotation at a constant body rate, measured with exactly the noise a fixed-R WB-3 EKF assumes."""
    t = np.arange(0.0, seconds, 1.0 / hz)
    q = rot.multiply(np.tile(rot.from_euler_zyx([0.1, 0.2, 0.3]), (len(t), 1)), rot.from_rotvec(np.outer(t, rate)))
    acc = rot.rotate(rot.conjugate(q), np.tile([0.0, 0.0, G], (len(t), 1))) + rng.normal(0.0, sa_g * G, (len(t), 3))
    mag = rot.rotate(rot.conjugate(q), np.tile(FIELD_NWU, (len(t), 1))) + rng.normal(0.0, sm_ut, (len(t), 3))
    imu = ImuSeries(t, np.tile(rate, (len(t), 1)) + rng.normal(0.0, sg, (len(t), 3)), acc, mag, frame="s")
    params = Wb3Params(adaptive=False, acc_var_g2=sa_g**2, mag_var=(sm_ut / np.linalg.norm(FIELD_NWU[:2])) ** 2, gyro_noise_rad_s=sg)
    return imu, q, params


def test_the_wb3_ekf_whose_model_matches_its_data_is_consistent_and_a_wrong_one_is_not():
    imu, q_true, params = matched_imu(np.random.default_rng(1), np.array([1.0, 0.5, -0.8]))
    late = imu.t_s > 5.0  # after the start's transient
    run = W.run(imu, params)
    c = consistency(nees(q_true[late], run.q[late], run.att_cov_rad2[late]))
    assert 2.0 < c.mean_nees < 5.0, c  # 3 for a consistent filter; the linearisation costs a little
    # the stated per-axis spread is the error's (the covariance is in the sensor frame, as the error is)
    d = rot.to_rotvec(rot.multiply(rot.conjugate(q_true[late]), run.q[late]))
    stated = np.sqrt(run.att_cov_rad2[late].diagonal(axis1=1, axis2=2).mean(axis=0))
    np.testing.assert_allclose(np.sqrt((d**2).mean(axis=0)), stated, rtol=0.35)
    wrong = W.run(imu, Wb3Params(**{**params.__dict__, "gyro_noise_rad_s": 0.0005, "acc_var_g2": 1e-6}))
    assert consistency(nees(q_true[late], wrong.q[late], wrong.att_cov_rad2[late])).verdict == "overconfident"


def test_the_kernels_covariance_equals_the_references_and_the_formula():
    imu, _, params = matched_imu(np.random.default_rng(2), np.array([0.3, -0.2, 0.5]), seconds=5.0)
    ker, ref = W.run(imu, params), W.run_reference(imu, params)
    assert ker.att_cov_rad2.dtype == np.float32  # half the memory; 1e-7 relative is nothing to a NEES
    np.testing.assert_allclose(ker.att_cov_rad2, ref.att_cov_rad2, rtol=2e-7, atol=1e-30)
    np.testing.assert_allclose(attitude_covariance(ker.state.x[:4], ker.state.P[:4, :4]), ker.att_cov_rad2[-1], rtol=2e-7)
    stacked = attitude_covariance(ker.q[:50], np.tile(ker.state.P[:4, :4], (50, 1, 1)))  # (T, ...) as one sample at a time
    np.testing.assert_allclose(stacked, [attitude_covariance(q, ker.state.P[:4, :4]) for q in ker.q[:50]], rtol=1e-12, atol=1e-300)
    # a covariance along q itself (the norm) is no attitude error
    q = np.array([0.3, -0.5, 0.2, 0.7]) / np.linalg.norm([0.3, -0.5, 0.2, 0.7])
    assert np.abs(attitude_covariance(q, np.outer(q, q))).max() < 1e-15


def test_the_score_takes_the_covariance_through_the_alignment_and_between_samples(monkeypatch):
    """A device with a stated covariance, aligned by a random q_world, q_body and clock offset and scored on a
    reference sampled between its samples: the score's NEES is the device's own at its samples (the covariance
    rotated by q_body), and between them the covariance is interpolated linearly; computed in chunks."""
    monkeypatch.setattr("imubench.pipeline.score.NEES_CHUNK", 1000)  # several chunks
    rng = np.random.default_rng(4)
    n = 3000
    t = np.arange(n) * 0.01
    cov = random_covariances(rng, n)
    q_true_dev = rot.multiply(random_quats(rng, 1), rot.from_rotvec(np.outer(t, [0.2, 0.1, -0.3])))
    q_dev = rot.multiply(q_true_dev, rot.from_rotvec(np.einsum("tij,tj->ti", np.linalg.cholesky(cov), rng.normal(size=(n, 3)))))
    al = Alignment(random_quats(rng, 1)[0], random_quats(rng, 1)[0], 0.5, 0.0, "truth")
    device = AttitudeSeries(t, q_dev, "dev_earth", "dev", cov_rad2=cov)
    at = lambda tt: rot.multiply(rot.multiply(al.q_world, rot.multiply(q_true_dev[:1], rot.from_rotvec(np.outer(tt, [0.2, 0.1, -0.3])))), al.q_body)  # noqa: E731
    reference = AttitudeSeries(al.reference_time(t), at(t), "world", "body")
    direct = nees(q_true_dev, q_dev, cov)  # the error and covariance in the device's own frame
    result = score(reference, {"dev": device}, align="truth", alignments={"dev": al})
    s = result.devices["dev"].samples
    np.testing.assert_allclose(s.nees, direct, rtol=1e-6)
    c = result.devices["dev"].errors.consistency
    assert c.mean_nees == pytest.approx(direct.mean(), rel=1e-6) and len(s.nees) > 2 * 1000
    assert result.as_dict()["devices"]["dev"]["consistency"]["verdict"] == c.verdict
    # halfway between the device's samples: the covariance is the mean of the two around
    t_mid = t[10:-10] + 0.005
    mid_ref = AttitudeSeries(al.reference_time(t_mid), at(t_mid), "world", "body")
    mid = score(mid_ref, {"dev": device}, align="truth", alignments={"dev": al}).devices["dev"].samples
    r = rot.to_matrix(al.q_body)
    half = r.T @ (0.5 * (cov[10:-10] + cov[11:-9])) @ r
    np.testing.assert_allclose(mid.nees, nees(mid.q_ref_wxyz, mid.q_dev_wxyz, half), rtol=1e-9)
    plain = attitude_errors(reference.q_wxyz, reference.q_wxyz)
    assert plain.consistency is None and "consistency" not in plain.as_dict()
    without = score(reference, {"dev": AttitudeSeries(t, q_dev, "dev_earth", "dev")}, align="truth", alignments={"dev": al})
    assert without.devices["dev"].samples.nees is None and without.devices["dev"].errors.consistency is None
