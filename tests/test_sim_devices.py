"""Device models of the virtual lab, checked against the truth they were made from."""


import numpy as np
import pytest
from conftest import documented

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.resample import slerp
from imubench.core.series import AttitudeSeries
from imubench.estimators.ic3 import euler_kf
from imubench.measures.metrics import attitude_errors
from imubench.sim import load_trial, parse_overrides, simulate
from imubench.sim.devices import Clock, sample


def run(name, *sets, seed=0):
    return simulate(load_trial(name, parse_overrides(sets)), seed)


def ic3_errors(sim, t_ref=None):
    """Truth-aligned InertiaCube3 errors (deg) per reference sample: the recording mapped by truth.json's model."""
    d = sim.devices["ic3"]
    offset, drift = d.clock.to_reference()
    q = rot.multiply(rot.multiply(d.q_world, sim.ic3.q_wxyz), d.q_body)  # q_ref = q_world q_dev q_body
    dev = AttitudeSeries(offset + (1 + drift * 1e-6) * sim.ic3.t_s, q, parent="vicon_world", child="lframe")
    t_ref = np.arange(0.5, sim.trial.duration_s - 0.5, 0.01) if t_ref is None else t_ref
    res = slerp(dev, t_ref, max_interval_s=0.5)
    q_true = sample(sim.truth.t_s, sim.truth.q_world_lframe, t_ref[res.keep])
    return t_ref[res.keep], q_true, res.series.q_wxyz


def test_clock_maps_back_to_reference_time(rng):
    clock = Clock(offset_s=1.3, drift_ppm=-87.0, jitter_s=0.0)
    t = np.sort(rng.uniform(0, 100, 1000))
    t_dev = clock.stamp(t, rng, "x")
    offset, drift = clock.to_reference()
    np.testing.assert_allclose(offset + (1 + drift * 1e-6) * t_dev, t, atol=1e-12)
    np.testing.assert_allclose(clock.true_time(t_dev), t, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_ic3_model_keeps_the_calibration_to_the_papers_fig_6(seed):
    """A calibration, not a validation: the InertiaCube3's polling parameters (sim_models/defaults.toml) were set
    to give Fig. 6's intervals (77 % at 25 ms, a long tail); this holds them there, on seeds it was not tuned on too."""
    sim = run("A", seed=seed)  # a 100 s trial
    dt_ms = np.diff(sim.ic3.t_s) * 1e3
    at_25 = np.mean((dt_ms >= 22.5) & (dt_ms < 27.5))
    assert abs(at_25 - 0.77) < 0.03
    assert np.mean(dt_ms > 80.0) > 0.12
    if seed == 0:  # the documents' figures are seed 0's
        for doc, pattern, share in (("docs/results.md", r"\| ([\d.]+) % in 22.5-27.5 ms, [\d.]+ % over 80 ms \(seed 0\)", at_25),
                                    ("docs/results.md", r"\| [\d.]+ % in 22.5-27.5 ms, ([\d.]+) % over 80 ms \(seed 0\)", np.mean(dt_ms > 80.0)),
                                    ("docs/virtual_lab.md", r"histogram: (\d+) % of intervals within", at_25),
                                    ("docs/virtual_lab.md", r"22.5-27.5 ms and (\d+) % over 80 ms", np.mean(dt_ms > 80.0))):
            quoted, half_digit = documented(doc, pattern)
            assert abs(100 * share - quoted) <= half_digit, f"{doc} says {quoted} %, the model gives {100 * share:.2f} %"
    wb3_dt_ms = np.diff(sim.wb3.t_s) * 1e3
    np.testing.assert_allclose(wb3_dt_ms, 5.0, atol=1e-9)  # Fig. 6: 100 % of WB-3 samples at 5 ms


def test_wb3_samples_are_quantised_and_saturate_at_table_i_ranges():
    sim = run("C", "wb3.mounting=[1.0, 0.0, 0.0, 0.0]", "motion.roll.peak_rate_deg_s=[520.0, 600.0]", "motion.roll.count=8")
    gyr = sim.wb3.gyr_rad_s
    lsb = 2 * np.radians([500.0, 500.0, 300.0]) / 4096
    counts = gyr / lsb
    np.testing.assert_allclose(counts, np.rint(counts), atol=1e-9)
    assert np.rint(counts).max(axis=0)[0] == 2047 and np.rint(counts).min(axis=0)[0] == -2048  # roll on the x gyro: clipped at +-500 deg/s
    assert np.degrees(np.abs(gyr[:, 0]).max()) <= 500.0 + 1e-9
    acc_counts = sim.wb3.acc_m_s2 / (2 * 19.6133 / 4096)
    np.testing.assert_allclose(acc_counts, np.rint(acc_counts), atol=1e-9)
    assert np.abs(acc_counts).max() <= 2048


def test_wb3_clock_and_mounting_in_the_truth_explain_its_gyro():
    sim = run("C")
    d = sim.devices["wb3"]
    offset, drift = d.clock.to_reference()
    t_ref = offset + (1 + drift * 1e-6) * sim.wb3.t_s
    true_rate = sample(sim.truth.t_s, sim.truth.sites["wb3"].gyr_rad_s, t_ref)
    expected = true_rate @ rot.to_matrix(d.q_body).T  # L-frame axes -> WB-3 frame
    err = np.degrees(np.abs(sim.wb3.gyr_rad_s - expected))
    assert np.sqrt((err**2).mean()) < 4.0  # bias, noise, 5 ms low-pass lag at up to 300 deg/s
    shifted = sample(sim.truth.t_s, sim.truth.sites["wb3"].gyr_rad_s, np.clip(t_ref + 0.03, 0, 40)) @ rot.to_matrix(d.q_body).T
    assert np.sqrt((np.degrees(sim.wb3.gyr_rad_s - shifted) ** 2).mean()) > 3 * np.sqrt((err**2).mean())
    wrong = true_rate @ rot.to_matrix(rot.from_rotvec([0.0, 0.0, 0.3])).T @ rot.to_matrix(d.q_body).T
    assert np.sqrt((np.degrees(sim.wb3.gyr_rad_s - wrong) ** 2).mean()) > 3 * np.sqrt((err**2).mean())


def test_static_devices_read_gravity_and_field_through_their_truth():
    sim = run("static", "duration_s=30.0")
    for name, (acc, mag) in {"wb3": (sim.wb3.acc_m_s2, sim.wb3.mag_uT)}.items():
        d = sim.devices[name]
        q_dev_world = rot.conjugate(rot.multiply(sim.truth.q_world_lframe[0], rot.conjugate(d.q_body)))
        g_dev = rot.rotate(q_dev_world, [0.0, 0.0, 9.81])
        b_dev = rot.rotate(q_dev_world, sim.field_world_uT)
        assert np.degrees(np.arccos(np.dot(acc.mean(0), g_dev) / np.linalg.norm(acc.mean(0)) / 9.81)) < 2.0  # gain, misalignment and bias errors: about 1 deg
        assert np.degrees(np.arccos(np.dot(mag.mean(0), b_dev) / np.linalg.norm(mag.mean(0)) / np.linalg.norm(b_dev))) < 2.0
        assert np.degrees(np.abs(sim.wb3.gyr_rad_s.mean(0))).max() < 5.0  # only the bias
    _, q_true, q_dev = ic3_errors(sim)
    e = attitude_errors(q_true, q_dev)
    assert e.rms_roll_deg < 0.6 and e.rms_pitch_deg < 0.6 and e.rms_yaw_deg < 2.5  # Table II: 0.25 / 1 deg (static)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def test_ic3_fails_near_90_deg_pitch_but_not_in_trial_d():
    sim = run("pitch90")
    _, q_true, q_dev = ic3_errors(sim)
    err = np.degrees(rot.angle_between(q_true, q_dev))
    d = sim.devices["ic3"]
    own = rot.multiply(rot.conjugate(d.q_world), rot.multiply(q_true, rot.conjugate(d.q_body)))  # its own true Euler angles
    pitch = np.degrees(rot.to_euler_zyx(own))[:, 1]
    _, q_true_d, q_dev_d = ic3_errors(run("D"))
    err_d = np.degrees(rot.angle_between(q_true_d, q_dev_d))
    assert rms(err[np.abs(pitch) > 80]) > 8.0 and rms(err[np.abs(pitch) > 80]) > 3 * rms(err_d)


def test_euler_filter_converges_to_the_static_attitude(rng):
    ypr = np.array([0.7, -0.4, 2.5])
    q = rot.from_euler_zyx(ypr)  # q_ned_sensor
    n = 2000
    f = rot.rotate(rot.conjugate(q), [0.0, 0.0, -9.81])  # specific force at rest in NED: up is -z
    b = rot.rotate(rot.conjugate(q), [20.0, 0.0, 40.0])
    out = euler_kf(1 / 180, np.zeros((n, 3)), np.tile(f, (n, 1)), np.tile(b, (n, 1)))
    np.testing.assert_allclose(out[-1], ypr, atol=1e-9)
    rate = np.tile([0.0, 0.0, 0.3], (n, 1))  # yawing at 0.3 rad/s while level: tracked
    level = rot.from_euler_zyx(np.column_stack([0.3 * np.arange(n) / 180, np.zeros(n), np.zeros(n)]))
    acc = rot.rotate(rot.conjugate(level), np.tile([0.0, 0.0, -9.81], (n, 1)))
    mag = rot.rotate(rot.conjugate(level), np.tile([20.0, 0.0, 40.0], (n, 1)))
    track = euler_kf(1 / 180, rate, acc, mag)
    assert np.degrees(np.abs(rot.angle_between(rot.from_euler_zyx(track), level))).max() < 0.5


def test_lowpass_equals_scipy_signal_bilinear_filter(rng):
    from scipy.signal import bilinear, lfilter, lfilter_zi

    from imubench.sim.devices import first_order_lowpass

    x = np.cumsum(rng.normal(size=(5000, 2)), axis=0) + 3.0
    b, a = np.array([1.0]), np.array([1.0])
    for fc in (140.0, 40.0):
        bd, ad = bilinear([2 * np.pi * fc], [1.0, 2 * np.pi * fc], fs=1000.0)
        b, a = np.convolve(b, bd), np.convolve(a, ad)
    expected = lfilter(b, a, x, axis=0, zi=lfilter_zi(b, a)[:, None] * x[0])[0]
    np.testing.assert_allclose(first_order_lowpass(x, 1000.0, [140.0, 40.0]), expected, rtol=0, atol=1e-9)
    t = np.arange(20000) / 1000.0
    slow = np.sin(2 * np.pi * 0.5 * t)[:, None]
    lag = np.argmax(np.correlate(first_order_lowpass(slow, 1000.0, [40.0])[:, 0], slow[:, 0], "full")) - (len(t) - 1)
    assert lag == round(1000 / (2 * np.pi * 40))  # the first-order group delay 1 / (2 pi f): 4 ms


def test_the_compiled_euler_filter_equals_its_interpreted_source():
    from imubench.estimators import ic3
    from imubench.sim import load_trial, simulate

    sim = simulate(load_trial("B"), 1)
    site = sim.truth.sites[next(iter(sim.truth.sites))]
    n = 3000
    gyr, acc, mag = (np.ascontiguousarray(a[5000 : 5000 + 10 * n : 5]) for a in (site.gyr_rad_s, site.acc_m_s2, site.mag_uT))
    p = ic3.EulerKfParams()
    g_tilt = np.array(ic3._gains(len(gyr), 1 / 200, p.rate_noise_rad_sqrt_s, p.tilt_noise_rad))
    g_head = np.array(ic3._gains(len(gyr), 1 / 200, p.rate_noise_rad_sqrt_s, p.heading_noise_rad))
    compiled, interpreted = np.empty((len(gyr), 3)), np.empty((len(gyr), 3))
    ic3._recursion(1 / 200, gyr, acc, mag, g_tilt, g_head, p.min_cos_pitch, compiled)
    ic3._recursion.py_func(1 / 200, gyr, acc, mag, g_tilt, g_head, p.min_cos_pitch, interpreted)
    np.testing.assert_allclose(compiled, interpreted, rtol=0, atol=1e-12)
    assert np.ptp(compiled[:, 0]) > 0.5  # it turned


def test_the_compiled_device_kernels_equal_numpy_and_lapack(rng):
    from scipy.linalg import solve_banded

    from imubench.sim import devices

    rhs = np.cumsum(rng.normal(size=(4000, 3)), axis=0)
    out = np.empty_like(rhs)
    devices._bidiagonal_solve(rhs, 0.93, out)
    lapack = solve_banded((1, 0), np.vstack([np.ones(len(rhs)), np.full(len(rhs), -0.93)]), rhs)
    np.testing.assert_allclose(out, lapack, rtol=1e-13, atol=1e-12)
    r, v = rot.to_matrix(rot.from_rotvec(rng.normal(size=3))), rng.normal(size=(500, 3))
    rotated = np.empty_like(v)
    devices._rotate_rows(r, v, rotated)
    np.testing.assert_array_equal(rotated, v[:, 0:1] * r[:, 0] + v[:, 1:2] * r[:, 1] + v[:, 2:3] * r[:, 2])
    np.testing.assert_allclose(rotated, v @ r.T, rtol=0, atol=1e-15)
    values, i, w = rng.normal(size=(50, 6)), rng.integers(0, 49, 300), rng.uniform(size=300)
    mixed = np.empty((300, 6))
    devices._interpolate(values, i, w, mixed)
    np.testing.assert_array_equal(mixed, values[i] * (1 - w[:, None]) + values[i + 1] * w[:, None])


def test_the_grid_sampler_takes_stretches_in_order_only():
    from imubench.sim.devices import GridSampler

    t_grid = np.arange(101) / 10.0
    sampler = GridSampler(0.0, 10.0, 101, np.array([0.05, 3.33, 9.99]), (1,))
    with pytest.raises(ImubenchError, match="out of order"):
        sampler.feed(40, t_grid[40:, None])
    sampler.feed(0, t_grid[:51, None])
    with pytest.raises(ImubenchError, match="ended before 1 of 3"):
        sampler.result()
    sampler.feed(50, t_grid[50:, None])
    np.testing.assert_allclose(sampler.result()[:, 0], [0.05, 3.33, 9.99], rtol=0, atol=1e-12)
    with pytest.raises(ImubenchError, match="increasing"):
        GridSampler(0.0, 10.0, 101, np.array([2.0, 1.0]), (1,))
