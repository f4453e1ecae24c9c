"""The WB-3 EKF: Jacobians, the kernel against the filterpy reference, bias, tracking, singularities."""

import numpy as np
import pytest

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import ImuSeries
from imubench.estimators import estimate
from imubench.estimators import wb3 as W
from imubench.estimators import wb3_model as M
from imubench.estimators.wb3_model import Wb3Params
from imubench.sim import load_trial, parse_overrides, simulate

G = 9.81
FIELD_NWU = np.array([30.0, 0.0, -35.0])  # north and down: a northern-hemisphere field in north-west-up


def numerical_jacobian(f, x, eps=1e-7):
    fx = f(x)
    jac = np.empty((len(fx), len(x)))
    for j in range(len(x)):
        d = np.zeros(len(x))
        d[j] = eps
        jac[:, j] = (f(x + d) - f(x - d)) / (2 * eps)
    return jac


def test_analytic_jacobians_match_numerical_ones(rng):
    p = Wb3Params()
    for _ in range(20):
        q = rot.from_rotation(__import__("scipy.spatial.transform", fromlist=["Rotation"]).Rotation.random(random_state=rng))
        x = np.concatenate([q, rng.normal(0, 0.05, 3)])
        gyr = rng.normal(0, 3.0, 3) * rng.choice([1.0, 1e-6])  # fast and nearly zero rates (the series branch)
        dt = 0.005
        _, F, _ = M.predict(x, gyr, dt, p)
        np.testing.assert_allclose(F, numerical_jacobian(lambda xx: M.predict(xx, gyr, dt, p)[0], x), atol=1e-8)
        np.testing.assert_allclose(M.jac_up(x), numerical_jacobian(M.h_up, x), atol=1e-8)
        np.testing.assert_allclose(M.jac_north(x), numerical_jacobian(M.h_north, x), atol=1e-8)
        R = rot.to_matrix(q)
        np.testing.assert_allclose(M.h_up(x), R.T @ [0, 0, 1], atol=1e-12)  # C g: gravity as the accelerometer reads it
        np.testing.assert_allclose(M.h_north(x), R.T @ [1, 0, 0], atol=1e-12)


def test_process_noise_maps_gyro_noise_through_the_propagation(rng):
    p = Wb3Params(gyro_noise_rad_s=0.01)
    x = np.concatenate([rot.from_rotvec([0.3, -0.2, 1.0]), np.zeros(3)])
    gyr = np.array([2.0, -1.0, 0.5])
    _, _, Q = M.predict(x, gyr, 0.01, p)
    G_num = numerical_jacobian(lambda g: M.predict(x, g, 0.01, p)[0][:4], gyr)
    np.testing.assert_allclose(Q[:4, :4], 0.01**2 * G_num @ G_num.T, atol=1e-14)


def synthetic_imu(q_nwu_sensor, t, gyr):
    acc = rot.rotate(rot.conjugate(q_nwu_sensor), np.tile([0.0, 0.0, G], (len(t), 1)))
    mag = rot.rotate(rot.conjugate(q_nwu_sensor), np.tile(FIELD_NWU, (len(t), 1)))
    return ImuSeries(t, gyr, acc, mag, frame="s")


def rotation_at_constant_rate(axis_rate, seconds=10.0, rate_hz=200.0, start=(0.1, 0.2, 0.3)):
    t = np.arange(0, seconds, 1 / rate_hz)
    q0 = rot.from_euler_zyx(start)
    q = rot.multiply(np.tile(q0, (len(t), 1)), rot.from_rotvec(np.outer(t, axis_rate)))  # body-frame rate
    return synthetic_imu(q, t, np.tile(axis_rate, (len(t), 1))), q


@pytest.mark.parametrize("axis_rate", [[0.0, 0.0, 1.0], [0.8, -0.5, 0.3]])
def test_a_constant_rate_rotation_is_tracked(axis_rate):
    imu, q_true = rotation_at_constant_rate(np.array(axis_rate))
    q = W.run(imu).q
    assert np.degrees(rot.angle_between(q, q_true)).max() < 0.5


@pytest.mark.parametrize("axis_rate", [[0.0, 1.5, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 3.0]])
def test_no_nan_through_90_deg_pitch_and_180_deg_rotations(axis_rate):
    imu, q_true = rotation_at_constant_rate(np.array(axis_rate), seconds=8.0, start=(0.0, 0.0, 0.0))
    pitch = rot.to_euler_zyx(q_true)[:, 1]
    assert axis_rate[1] == 0 or np.abs(pitch).max() > np.radians(89)  # it does pass the singularity
    assert np.degrees(rot.angle(q_true)).max() > 179  # and 180 deg
    for result in (W.run(imu), W.run_reference(imu)):
        assert np.isfinite(result.q).all() and np.isfinite(result.bias_rad_s).all()
        assert np.degrees(rot.angle_between(result.q, q_true)).max() < 1.0


def short(imu, n):
    return ImuSeries(imu.t_s[:n], imu.gyr_rad_s[:n], imu.acc_m_s2[:n], imu.mag_uT[:n] if imu.mag_uT is not None else None, frame=imu.frame)


@pytest.fixture(scope="module")
def trial_b_wb3():
    return simulate(load_trial("B"), 2).wb3


@pytest.mark.parametrize("params", [Wb3Params(), Wb3Params(adaptive=False, acc_var_g2=3e-3)])
def test_kernel_equals_the_filterpy_reference_on_every_sample(trial_b_wb3, params):
    imu = short(trial_b_wb3, 2500)  # 12.5 s of free rotation
    ref, ker = W.run_reference(imu, params), W.run(imu, params)
    for a, b in ((ref.q, ker.q), (ref.bias_rad_s, ker.bias_rad_s), (ref.acc_var_g2, ker.acc_var_g2), (ref.innovation_acc, ker.innovation_acc)):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ker.nis_mag, ref.nis_mag, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ker.state.P, ref.state.P, atol=1e-12)
    assert ker.state.n == ref.state.n == 2500 and np.allclose(ker.state.acc_norms, ref.state.acc_norms)


def test_kernel_equals_the_reference_without_magnetometer(trial_b_wb3):
    full = short(trial_b_wb3, 1000)
    imu = ImuSeries(full.t_s, full.gyr_rad_s, full.acc_m_s2, None, frame="s")
    np.testing.assert_allclose(W.run(imu).q, W.run_reference(imu).q, atol=1e-9)
    assert estimate(imu, "wb3").parent == "wb3ekf_earth_6d"


def test_a_run_resumed_from_its_state_continues_exactly(trial_b_wb3):
    imu = short(trial_b_wb3, 2000)
    first = ImuSeries(imu.t_s[:1200], imu.gyr_rad_s[:1200], imu.acc_m_s2[:1200], imu.mag_uT[:1200], frame="s")
    rest = ImuSeries(imu.t_s[1200:], imu.gyr_rad_s[1200:], imu.acc_m_s2[1200:], imu.mag_uT[1200:], frame="s")
    whole = W.run(imu)
    head = W.run(first)
    tail = W.run(rest, state=head.state)
    np.testing.assert_allclose(np.vstack([head.q, tail.q]), whole.q, atol=1e-12)
    tail_ref = W.run_reference(short(rest, 300), state=head.state)  # the reference resumes from the kernel's state too
    np.testing.assert_allclose(tail_ref.q, tail.q[:300], atol=1e-9)


def test_gyro_bias_recovered_within_10_percent_after_a_static_minute():
    sim = simulate(load_trial("static", parse_overrides(["duration_s=60.0", "wb3.gyro_bias_walk_deg_s_sqrt_s=0.0"])), 3)
    true_bias = np.asarray(sim.devices["wb3"].info["gyro_bias_start_rad_s"])
    est = W.run(sim.wb3).bias_rad_s[-1]
    assert np.linalg.norm(true_bias) > np.radians(0.5)
    assert np.linalg.norm(est - true_bias) < 0.1 * np.linalg.norm(true_bias)


def test_bad_parameters_are_clear_errors(trial_b_wb3):
    with pytest.raises(ImubenchError, match=r"unknown WB-3 filter parameters \['gain'\]"):
        estimate(trial_b_wb3, "wb3", gain=1.0)
    with pytest.raises(ImubenchError, match="mag_var must be a positive number"):
        estimate(trial_b_wb3, "wb3", mag_var=-1.0)
