"""The fast synchronisation and alignment method: round trips against injected truth."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imubench.cli.main import main
from imubench.core import rotations as rot
from imubench.core.markers import to_attitude
from imubench.pipeline.score import score
from imubench.sim import load_trial, parse_overrides, simulate
from imubench.sim.devices import Clock, ideal_device, poll_times
from imubench.sync import Alignment
from imubench.sync.fast import align_fast, closed_form_rotations


@pytest.fixture(scope="module")
def trial_b():
    sim = simulate(load_trial("B", parse_overrides(["vicon.occlusion_rate_hz=0.1", "vicon.occlusion_mean_s=0.3"])), 4)
    return sim, to_attitude(sim.vicon, method="three")


def random_frames(rng):
    return rot.from_rotation(Rotation.random(random_state=rng)), rot.from_rotation(Rotation.random(random_state=rng))


def regular_times(clock, duration, rate=200.0):
    return clock.sample_times(rate, duration)[1]


def deg(a, b):
    return float(np.degrees(rot.angle_between(a, b)))


def test_closed_form_recovers_any_pair_of_rotations_exactly(rng):
    t = np.linspace(0, 20, 2000)
    q_dev = rot.from_rotvec(np.column_stack([2 * np.sin(0.7 * t), 1.5 * np.cos(0.3 * t + 1), t]))  # a tumbling trajectory
    q_dev = q_dev * rng.choice([-1.0, 1.0], (len(t), 1))
    a, b = random_frames(rng)
    q_ref = rot.multiply(rot.multiply(a, q_dev), b) * rng.choice([-1.0, 1.0], (len(t), 1))  # random signs on both
    a_hat, b_hat, _ = closed_form_rotations(q_ref, q_dev)
    assert deg(a_hat, a) < 1e-6 and deg(b_hat, b) < 1e-6


@pytest.mark.parametrize("timing", ["regular", "ic3"])
def test_fast_method_recovers_rotations_offset_and_drift(trial_b, timing, rng):
    sim, ref = trial_b
    q_world, q_body = random_frames(rng)
    clock = Clock(1.37, -83.0, 0.0002 if timing == "regular" else 0.001)
    t = regular_times(clock, sim.trial.duration_s) if timing == "regular" else poll_times(sim.trial.config["ic3"], sim.trial.duration_s, clock.rate, rng)
    dev = ideal_device(sim.truth, t, q_world, q_body, clock, np.radians(0.5), rng)
    al = align_fast(ref, dev)
    offset, drift = clock.to_reference()
    assert len(ref.gap_t_s) > 0  # the reference has gaps
    # the documented p95 over 20 seeds (README, bench/sync_accuracy.py) with a margin of 2: 0.020 / 0.024 deg at 200 Hz, 0.039 / 0.046
    # with the InertiaCube3's timing (a drift applied with the wrong sign when pairing samples gives 0.06-0.07 deg)
    limit = 0.05 if timing == "regular" else 0.1
    assert deg(al.q_world, q_world) < limit and deg(al.q_body, q_body) < limit
    assert abs(al.offset_s - offset) < (0.5e-3 if timing == "regular" else 1e-3)
    # the offset is stated at device time 0, far from the recording's middle: its 1-sigma carries the drift's over that span
    t_mid = float(np.mean(dev.t_s))  # on the device's clock
    assert al.uncertainty["offset_s"] >= abs(t_mid) * al.uncertainty["drift_ppm"] * 1e-6
    assert al.diagnostics["drift_identifiable"] and abs(al.drift_ppm - drift) < (6.0 if timing == "regular" else 25.0)
    assert al.diagnostics["observable"] and not al.flags
    assert 0 < al.uncertainty["world_deg"] < 0.2 and 0 < al.uncertainty["offset_s"] < 2e-3


def test_single_axis_motion_is_flagged_and_a_held_body_rotation_resolves_it(rng):
    sim = simulate(load_trial("C"), 2)
    ref = to_attitude(sim.vicon)
    q_world, q_body = random_frames(rng)
    clock = Clock(-0.8, 40.0, 0.0002)
    t = regular_times(clock, sim.trial.duration_s)
    truth = Alignment(q_world, q_body, *clock.to_reference(), "truth")
    for noise_deg in (0.0, 0.2):
        dev = ideal_device(sim.truth, t, q_world, q_body, clock, np.radians(noise_deg), rng)
        free = align_fast(ref, dev)
        assert not free.diagnostics["observable"] and any(f.startswith("single_axis") for f in free.flags)
        aligned, truth_aligned = free.apply(dev, ref), truth.apply(dev, ref)
        if noise_deg == 0:  # the split is arbitrary, the aligned attitude is not
            assert np.degrees(rot.angle_between(aligned.q_wxyz, truth_aligned.q_wxyz)).max() < 0.05
        else:  # with noise, split members differ only in how the noise projects: the score is the same
            errs = [score(ref, {"d": a}).devices["d"].errors.total_rmse_deg for a in (aligned, truth_aligned)]
            assert abs(errs[0] - errs[1]) < 0.01
    held = align_fast(ref, dev, q_body=q_body)
    assert held.diagnostics["observable"] and deg(held.q_world, q_world) < 0.05


def test_drift_of_a_short_recording_is_not_reported(trial_b, rng):
    sim, ref = trial_b
    q_world, q_body = random_frames(rng)
    clock = Clock(0.4, 60.0, 0.001)
    t = poll_times(sim.trial.config["ic3"], sim.trial.duration_s, clock.rate, rng)
    t = t[t < 12.0]  # twelve seconds of a noisy 40 Hz device
    dev = ideal_device(sim.truth, t, q_world, q_body, clock, np.radians(1.5), rng)
    al = align_fast(ref, dev)
    assert not al.diagnostics["drift_identifiable"] and al.drift_ppm == 0.0
    assert any(f.startswith("drift_not_identifiable") for f in al.flags)
    assert al.uncertainty["drift_ppm"] > 10.0


def test_alignment_survives_json(rng):
    a, b = random_frames(rng)
    al = Alignment(a, b, 1.25, -12.5, "fast", uncertainty={"offset_s": 1e-4}, diagnostics={"observable": False}, flags=("x",))
    back = Alignment.from_dict(json.loads(json.dumps(al.as_dict())))
    assert deg(back.q_world, a) < 1e-12 and back.offset_s == 1.25 and back.drift_ppm == -12.5 and back.flags == ("x",)


def test_score_dir_fast_reports_clock_uncertainty_and_truth_error(tmp_path):
    out = tmp_path / "B"
    assert main(["-q", "simulate", "B", "--out", str(out), "--seed", "6"]) == 0
    assert main(["-q", "score", str(out), "--filter", "wb3", "--method", "fast", "--json", str(tmp_path / "s.json")]) == 0
    dev = json.loads((tmp_path / "s.json").read_text())["devices"]["wb3"]
    al = dev["alignment"]
    assert al["method"] == "fast" and set(al["clock"]) == {"offset_s", "drift_ppm"} and al["runtime_s"] > 0
    assert {"offset_s", "drift_ppm", "world_deg", "body_deg"} <= set(al["uncertainty"]) and isinstance(al["observable"], bool)
    # the truth error is the fitted alignment against truth.json's, computed here independently (scipy)
    truth = json.loads((out / "truth.json").read_text())["devices"]["wb3"]
    te = dev["truth_error"]
    fitted = {k: Rotation.from_quat(al[f"{k}_wxyz"], scalar_first=True) for k in ("q_world", "q_body")}
    for k, key in (("q_world", "world_deg"), ("q_body", "body_deg")):
        true = Rotation.from_quat(truth[f"{k}_wxyz"], scalar_first=True)
        assert te[key] == pytest.approx(np.degrees((fitted[k].inv() * true).magnitude()), abs=1e-9)
    assert te["offset_ms"] == pytest.approx((al["clock"]["offset_s"] - truth["offset_s"]) * 1e3, abs=1e-9)
    assert te["drift_ppm"] == pytest.approx(al["clock"]["drift_ppm"] - truth["drift_ppm"], abs=1e-6)
    # what the fast method gets on the WB-3 EKF's output of trial B: the rotations within 3 of their stated 1-sigma
    # (1.6 deg against 1.5, 0.40 against 0.79 with seed 6); the clock is the estimator's, its lag in the offset
    # (-2.6 ms: the sensors' 4-6 ms low-pass delay, docs/sync.md), so it is held to that, not to its 0.4 ms sigma
    sig = al["uncertainty"]
    assert 0 < sig["world_deg"] < 3 and 0 < sig["body_deg"] < 3 and 0 < sig["offset_s"] < 2e-3
    assert te["world_deg"] < 3 * sig["world_deg"] and te["body_deg"] < 3 * sig["body_deg"]
    assert -6.0 < te["offset_ms"] < 0.5 and "true_errors" in dev
    assert main(["-q", "score", str(out), "--filter", "wb3", "--method", "fast", "--body-from", "gyro", "--json", str(tmp_path / "g.json")]) == 0
    gyro_route = json.loads((tmp_path / "g.json").read_text())["devices"]["wb3"]
    # q_body from the raw gyro alone, nothing from the estimator: closer to the truth than from the attitudes (0.18 deg)
    assert gyro_route["alignment"]["diagnostics"]["body_from"] == "gyro" and gyro_route["truth_error"]["body_deg"] < 0.3
    # cross-validated: fit on the first half, score the second
    assert main(["-q", "score", str(out), "--filter", "wb3", "--method", "fast", "--fit-on", "0:25", "--json", str(tmp_path / "cv.json")]) == 0
    cv = json.loads((tmp_path / "cv.json").read_text())["devices"]["wb3"]["cross_validation"]
    assert cv["fit_on_s"] == [[0.0, 25.0]] and cv["held_out"]["total_rmse_deg"] > 0 and cv["in_sample"]["n_samples"] > 2000
    assert cv["held_out"]["n_samples"] + cv["in_sample"]["n_samples"] >= 4900
    # reuse its rotations on another trial of the same rig: only the clock is estimated
    other = tmp_path / "C"
    assert main(["-q", "simulate", "C", "--out", str(other), "--seed", "6"]) == 0
    assert main(["-q", "score", str(other), "--filter", "wb3", "--method", "fast", "--alignment", str(tmp_path / "s.json"),
                 "--json", str(tmp_path / "c.json")]) == 0
    reused = json.loads((tmp_path / "c.json").read_text())["devices"]["wb3"]["alignment"]
    assert reused["q_body_wxyz"] == pytest.approx(al["q_body_wxyz"]) and reused["diagnostics"]["held"] == "both"


def test_body_rotation_from_the_raw_gyro_alone(trial_b, rng):
    from imubench.core.series import ImuSeries
    from imubench.sim.devices import sample
    from imubench.sync.fast import body_from_gyro

    sim, ref = trial_b
    _, q_body = random_frames(rng)
    clock = Clock(-1.2, 70.0, 0.0)
    t = regular_times(clock, sim.trial.duration_s)
    w_lframe = sample(sim.truth.t_s, sim.truth.sites["wb3"].gyr_rad_s, t)  # body rate in L-frame axes
    gyr = w_lframe @ rot.to_matrix(q_body).T + np.radians([1.0, -2.0, 0.5]) + rng.normal(0, 0.003, (len(t), 3))
    imu = ImuSeries(clock.stamp(t, rng, "gyro"), gyr, np.tile([0.0, 0.0, 9.81], (len(t), 1)), frame="device")
    offset, drift = clock.to_reference()
    assert deg(body_from_gyro(ref, imu, offset, drift), q_body) < 0.1  # whatever the gyro bias


def test_broad_trial_through_filter_and_fast_method(tmp_path):
    from conftest import BROAD_02

    out = tmp_path / "broad.json"
    assert main(["-q", "score", "--reference", f"{BROAD_02}#optical", "--device", f"imu={BROAD_02}#imu", "--filter", "vqf9d",
                 "--method", "fast", "--mask", "movement", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    al = doc["devices"]["imu"]["alignment"]
    # BROAD is synchronised and aligned by its authors: the fast method finds nearly nothing to do
    # (2 ms, of which half a 286 Hz sample is the filter's rate-integration convention)
    assert abs(al["clock"]["offset_s"]) < 3e-3 and abs(al["clock"]["drift_ppm"]) < 10
    assert deg(np.array(al["q_world_wxyz"]), np.array([1.0, 0, 0, 0])) < 1.0 and deg(np.array(al["q_body_wxyz"]), np.array([1.0, 0, 0, 0])) < 0.5
    assert doc["data_attribution"] and "CC BY 4.0" in doc["data_attribution"][0]


def test_clock_fit_derivatives_and_minimum_agree_with_scipy(trial_b, rng):
    """The clock fit's closed-form Jacobian equals finite differences of its residuals, and its robust
    Levenberg-Marquardt reaches the minimum that scipy's least_squares (soft-L1, numeric Jacobian) finds."""
    from scipy.optimize import least_squares

    from imubench.sync.fast import _ClockProblem, _increments

    sim, ref = trial_b
    q_world, q_body = random_frames(rng)
    clock = Clock(0.7, 40.0, 0.0002)
    dev = ideal_device(sim.truth, regular_times(clock, sim.trial.duration_s), q_world, q_body, clock, np.radians(0.5), rng)
    offset, drift = clock.to_reference()
    t1, t2, delta = _increments(dev, 0.5)
    t1, t2, delta = t1[::4], t2[::4], delta[::4]
    mapped = rot.multiply(rot.multiply(rot.conjugate(q_body), delta), q_body)
    problem = _ClockProblem(ref, t1, t2, mapped, 0.25)
    start = (offset + 2e-3, drift - 20.0)
    r, jac = problem.terms(*start)
    for k, h in ((0, 1e-6), (1, 1e-2)):
        p_hi, p_lo = list(start), list(start)
        p_hi[k] += h
        p_lo[k] -= h
        numeric = (problem.terms(*p_hi)[0] - problem.terms(*p_lo)[0]) / (2 * h)
        smooth = np.abs(numeric - jac[:, :, k]).max(axis=1) < 1e3 * h  # a SLERP kink (a sample time) inside +-h is not smooth
        assert smooth.mean() > 0.95
        np.testing.assert_allclose(jac[smooth, :, k], numeric[smooth], rtol=1e-3, atol=1e-4 * np.abs(jac[:, :, k]).max())
    scale = 3.0 * float(np.median(np.linalg.norm(r, axis=1)))
    (ours,), ours_drift = problem.fit(*start, scale)
    ref_fit = least_squares(lambda p: problem.terms(p[0], p[1])[0].ravel(), list(start), loss="soft_l1", f_scale=scale,
                            x_scale=[1e-3, 10.0], xtol=1e-12, ftol=1e-12)
    assert abs(ours - ref_fit.x[0]) < 2e-6 and abs(ours_drift - ref_fit.x[1]) < 0.05
    assert abs(ours - offset) < 1e-3 and abs(ours_drift - drift) < 30.0  # the drift p95 is 9-16 ppm (bench/sync_accuracy.py)


def test_a_fit_that_cannot_succeed_fails_without_refining_its_clock():
    """BROAD 07's first 90 s with the gyro clipped at 2 rad/s: the WB-3 EKF's attitudes fit no pair of rotations. The
    rotations at the gross clock already leave over 60 deg, so the fast method gives up there (flag ``gave_up``: no
    fine clock, no uncertainties); the acceptance test fails it for the same figures as when it refines everything."""
    import dataclasses

    from conftest import REPO

    from imubench.pipeline.evaluation import AlignOptions, evaluate
    from imubench.pipeline.loading import load_session
    from imubench.sync.fast import FastSettings

    path = REPO / "data" / "broad" / "07_undisturbed_fast_rotation_B.hdf5"
    s = load_session(reference=f"{path}#optical", devices=[("imu", f"{path}#imu")], raw=True)
    imu, ref = s.devices["imu"], s.reference
    keep = imu.t_s < imu.t_s[0] + 90.0
    imu = dataclasses.replace(imu, t_s=imu.t_s[keep], gyr_rad_s=np.clip(imu.gyr_rad_s[keep], -2.0, 2.0), acc_m_s2=imu.acc_m_s2[keep],
                              mag_uT=imu.mag_uT[keep])
    s = dataclasses.replace(s, reference=ref.subset(ref.t_s < ref.t_s[0] + 95.0), devices={"imu": imu})
    quick = evaluate(s, method="fast", estimator="wb3").devices["imu"].alignment
    whole = evaluate(s, method="fast", estimator="wb3", options=AlignOptions(settings=FastSettings(give_up_residual_deg=np.inf))).devices["imu"].alignment
    assert quick.status == whole.status == "failed" and any(f.startswith("gave_up") for f in quick.flags)
    assert not any(f.startswith("gave_up") for f in whole.flags) and np.isfinite(whole.uncertainty["offset_s"])
    reasons = [r.split(":")[0] for r in quick.failure]
    assert reasons == [r.split(":")[0] for r in whole.failure] and reasons[:2] == ["residual", "inliers"]
    assert quick.diagnostics["residual_rms_deg"] == pytest.approx(whole.diagnostics["residual_rms_deg"], abs=1.0)
    assert abs(quick.offset_s - whole.offset_s) < 0.02  # the gross clock, within a few samples of the refined one


def test_the_permutation_checks_shared_rates_are_computed_once_per_series_and_change_nothing(trial_b, rng, monkeypatch):
    """The quick refits of the permutation check share each stream's rates (:func:`rates_once`): the same residual to
    the last bit as computing them afresh, and one computation per series object, not per pair."""
    import dataclasses

    from imubench.sync import fast

    sim, ref = trial_b
    q_world, q_body = random_frames(rng)
    clock = Clock(0.8, -12.0, 0.0)
    dev = ideal_device(sim.truth, regular_times(clock, sim.trial.duration_s), q_world, q_body, clock, np.radians(0.5), rng)
    conj = dataclasses.replace(dev, q_wxyz=rot.conjugate(dev.q_wxyz))
    pairs = [(ref, dev), (ref, conj), (ref, dev)]
    fresh = [fast.quick_residual_deg(r, d) for r, d in pairs]
    computed = []
    real = fast.reference_rates
    monkeypatch.setattr(fast, "reference_rates", lambda series, settings=fast.FastSettings(): computed.append(series) or real(series, settings))
    shared = fast.rates_once()
    assert [fast.quick_residual_deg(r, d, rates_of=shared) for r, d in pairs] == fresh
    assert [id(s) for s in computed] == [id(ref), id(dev), id(conj)]
    assert fresh[0] < 1.0 < fresh[1]  # the conjugated device fits far worse: what the check compares
