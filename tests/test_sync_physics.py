"""The physics method: clock, q_body and q_world from the raw sensors and the reference alone."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import simulated_folder
from scipy.spatial.transform import Rotation

from imubench.cli.main import main
from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.latency import parse_latency
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.pipeline import evaluation as ev
from imubench.pipeline.loading import load_rig, load_session
from imubench.sim import load_trial, parse_overrides, simulate
from imubench.sync import physics
from imubench.sync.fast import FastSettings, rotation_axis_spread
from imubench.sync.physics import align_physics, gyro_frame, measure_physics

G = 9.80665


def rig(*, single_axis=False, rest=True, latency_s=0.005, offset_s=0.8, drift_ppm=40.0, seed=3, mag=True, duration_s=40.0, tilt_deg=(0.0, 0.0),
        positions=True):
    """A synthetic rig with exact truth: the reference attitude at 100 Hz (its body's origin, the rotation centre, fixed
    at 1.2 m: its positions), and a 200 Hz IMU with a known q_body, gyro bias, hard-iron offset, field, clock and sensor
    latency; its ideal attitude in NWU. ``tilt_deg``: the reference world turned off level about its x, then its y axis."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 0.001)  # 1 kHz truth
    active = np.clip((t - (2.0 if rest else -1.0)) / 1.0, 0, 1) * np.clip(((duration_s - (2.0 if rest else -1.0)) - t) / 1.0, 0, 1)
    if single_axis:
        rate = np.column_stack([2.0 * np.sin(2 * np.pi * 0.4 * t) + (0.0 if rest else 1.5), 0 * t, 0 * t]) * active[:, None]
    else:
        rate = np.column_stack([np.sin(2 * np.pi * f * t + p) * a for f, p, a in ((0.3, 0.1, 2.0), (0.5, 1.0, 1.5), (0.41, 2.0, 1.8))])
        rate = rate * active[:, None]
    q = np.zeros((len(t), 4))
    q[0] = rot.from_rotvec([0.2, -0.1, 0.7])
    steps = rot.from_rotvec(0.5 * (rate[:-1] + rate[1:]) * 0.001)  # body rates, midpoint rule: no half-sample lag
    for k in range(1, len(t)):
        q[k] = rot.multiply(q[k - 1], steps[k - 1])
    q_body = rot.from_rotation(Rotation.random(random_state=rng))
    heading = 0.9
    field = earth.field_world_uT(46.0, math.radians(49.0), heading)
    bias = np.array([0.01, -0.02, 0.015])
    hard_iron = np.array([0.4, -0.3, 0.2])
    r_b = rot.to_matrix(q_body)
    r_t = rot.to_matrix(q).transpose(0, 2, 1)  # world -> L-frame
    gyr = rate @ r_b.T + bias
    acc = np.einsum("ij,njk,k->ni", r_b, r_t, [0.0, 0.0, G])  # the sensors at the rotation centre
    mg = np.einsum("ij,njk,k->ni", r_b, r_t, field) + hard_iron
    t_true = np.arange(0.1, duration_s - 0.1, 0.005)
    idx = lambda tt: np.clip(np.rint(tt * 1000).astype(int), 0, len(t) - 1)  # noqa: E731
    sampled = idx(t_true - latency_s)  # a sample taken at t measures the motion at t - latency
    t_dev = (t_true - offset_s) / (1 + drift_ppm * 1e-6)  # t_ref = offset + (1 + drift) t_dev
    imu = ImuSeries(t_dev, gyr[sampled], acc[sampled], mg[sampled] if mag else None, frame="dev", source="rig imu")
    q_world = earth.q_world_earth("nwu", heading)
    q_dev = rot.multiply(rot.multiply(rot.conjugate(q_world), q[idx(t_true)]), rot.conjugate(q_body))
    device = AttitudeSeries(t_dev, q_dev, "ekf_nwu", "dev", source="rig attitude")
    ref_t = np.arange(0.0, duration_s, 0.01)
    q_tilt = rot.multiply(rot.from_rotvec([math.radians(tilt_deg[0]), 0, 0]), rot.from_rotvec([0, math.radians(tilt_deg[1]), 0]))  # q_level_ref
    reference = AttitudeSeries(ref_t, rot.multiply(rot.conjugate(q_tilt), q[idx(ref_t)]), "vicon_world", "lframe", source="rig reference",
                               positions_m=np.tile(rot.rotate(rot.conjugate(q_tilt), [0.0, 0.0, 1.2]), (len(ref_t), 1)) if positions else None)
    q_world = rot.multiply(rot.conjugate(q_tilt), q_world)
    truth = {"q_world": q_world, "q_body": q_body, "offset_s": offset_s, "drift_ppm": drift_ppm, "bias": bias, "hard_iron": hard_iron,
             "field": rot.rotate(rot.conjugate(q_tilt), field), "up": rot.rotate(rot.conjugate(q_tilt), [0.0, 0.0, 1.0])}
    return reference, device, imu, truth


def _errors(al, truth):
    return (np.degrees(rot.angle_between(al.q_world, truth["q_world"])), np.degrees(rot.angle_between(al.q_body, truth["q_body"])),
            (al.offset_s - truth["offset_s"]) * 1e3)


def test_an_exact_rig_is_recovered_exactly():
    reference, device, imu, truth = rig()
    al = align_physics(reference, device, imu, latency_s=0.005)
    world, body, offset_ms = _errors(al, truth)
    assert world < 0.02 and body < 0.02 and abs(offset_ms) < 0.1
    assert al.drift_ppm == pytest.approx(truth["drift_ppm"], abs=2.0)
    np.testing.assert_allclose(al.diagnostics["gyro_bias_rad_s"], truth["bias"], atol=2e-4)
    np.testing.assert_allclose(al.diagnostics["hard_iron_uT"], truth["hard_iron"], atol=0.05)
    np.testing.assert_allclose(al.diagnostics["field_world_uT"], truth["field"], atol=0.1)
    assert al.diagnostics["field_dip_deg"] == pytest.approx(49.0, abs=0.05)
    assert al.diagnostics["gravity_to_vertical_deg"] < 0.05 and al.flags == ()
    assert al.diagnostics["latency_s"]["gyr"] == [0.005] * 3 and al.method == "physics"


def test_a_tilted_reference_world_is_measured_and_built_into_q_world():
    """The reference world 1.4 deg off level under a 49 deg dip: physics measures the vertical from the accelerometer (the
    rig's positions give its accelerations), builds q_world and north on it, and says so; with +z taken for up north would
    be off by about 1.6 deg."""
    reference, device, imu, truth = rig(tilt_deg=(1.0, -1.0))
    al = align_physics(reference, device, imu, latency_s=0.005)
    world, body, _ = _errors(al, truth)
    vertical = al.diagnostics["vertical"]
    assert vertical["identified"] == 2 and vertical["source"] == "motion"
    assert np.degrees(np.arccos(np.clip(np.dot(vertical["up_world"], truth["up"]), -1, 1))) < 0.02
    assert world < 0.03 and body < 0.02
    assert any(f.startswith("world_tilted") for f in al.flags)
    # without the reference's positions its rests alone (two poses) cannot tell a tilt from the accelerometer's bias: held level, said
    reference, device, imu, truth = rig(tilt_deg=(1.0, -1.0), positions=False)
    al = align_physics(reference, device, imu, latency_s=0.005)
    assert al.diagnostics["vertical"]["source"] == "rests" and al.diagnostics["vertical"]["identified"] == 0
    assert any(f.startswith("tilt_not_identified") for f in al.flags)
    assert al.uncertainty["tilt_deg"] == pytest.approx(1.0) and al.uncertainty["world_deg"] > _errors(al, truth)[0] / 2


def test_the_declared_latency_is_taken_out_of_the_clock():
    reference, device, imu, truth = rig(latency_s=0.006)
    declared = align_physics(reference, device, imu, latency_s={"gyr": 0.006, "acc": 0.006, "mag": 0.006})
    undeclared = align_physics(reference, device, imu)
    assert abs(_errors(declared, truth)[2]) < 0.1
    assert _errors(undeclared, truth)[2] == pytest.approx(-6.0, abs=0.2)  # the sensor's delay went into the offset
    assert any(f.startswith("latency_not_declared") for f in undeclared.flags)


def test_single_axis_motion_is_pinned_by_gravity_and_the_unseen_field_direction_is_flagged():
    reference, device, imu, truth = rig(single_axis=True)
    al = align_physics(reference, device, imu, latency_s=0.005)
    world, body, offset_ms = _errors(al, truth)
    assert body < 0.05 and abs(offset_ms) < 0.1
    assert world < 1.5  # the hard-iron offset along the motion axis is seen as field: the limit that is flagged
    names = [f.split(":")[0] for f in al.flags]
    assert "single_axis" in names and "field_axis_unobservable" in names
    assert al.uncertainty["world_deg"] > world  # the stated uncertainty covers what the prior could not see


def test_single_axis_motion_without_rest_is_refused():
    reference, device, imu, _ = rig(single_axis=True, rest=False)
    with pytest.raises(ImubenchError, match="without a rest period"):
        align_physics(reference, device, imu, latency_s=0.005)


def test_a_6d_estimator_gets_its_heading_fitted_and_its_tilt_from_physics():
    reference, device, imu, truth = rig()
    spin = rot.from_rotvec([0.0, 0.0, 1.1])  # a 6D filter's arbitrary heading
    six_d = AttitudeSeries(device.t_s, rot.multiply(spin, device.q_wxyz), "filter_earth_6d", "dev")
    al = align_physics(reference, six_d, imu, latency_s=0.005)
    assert any(f.startswith("heading_fitted") for f in al.flags)
    expected = rot.multiply(truth["q_world"], rot.conjugate(spin))
    assert np.degrees(rot.angle_between(al.q_world, expected)) < 0.05


def test_a_magnetic_earth_frame_needs_a_magnetometer():
    reference, device, imu, _ = rig(mag=False)
    with pytest.raises(ImubenchError, match="no magnetometer"):
        align_physics(reference, device, imu, latency_s=0.005)


@pytest.mark.parametrize(("value", "match"), [
    (-0.001, r"latency_s: expected a latency"), ({"gyr": [0.1, 0.2]}, "one latency or three"),
    ({"gyro": 0.1}, "unknown sensors"), ("5 ms", "expected seconds"), ({"acc": True}, "latency_s.acc"),
])
def test_bad_latencies_are_refused(value, match):
    with pytest.raises(ImubenchError, match=match):
        parse_latency(value)


def test_a_manifest_latency_reaches_the_method_and_a_bad_one_names_the_file(tmp_path_factory, tmp_path):
    folder = simulated_folder(tmp_path_factory, "B", 2)
    doc = json.loads((folder / "manifest.json").read_text())
    assert doc["devices"]["wb3"]["latency_s"]["gyr"][2] == pytest.approx(1 / (2 * math.pi * 88) + 1 / (2 * math.pi * 40))
    out = tmp_path / "p.json"
    assert main(["-q", "score", str(folder), "--only", "wb3", "--filter", "wb3", "--method", "physics", "--json", str(out)]) == 0
    dev = json.loads(out.read_text())["devices"]["wb3"]
    al = dev["alignment"]
    assert al["method"] == "physics" and al["diagnostics"]["latency_declared"] is True
    assert abs(dev["truth_error"]["offset_ms"]) < 1.0 and dev["truth_error"]["world_deg"] < 1.0 and dev["truth_error"]["body_deg"] < 1.0
    assert abs(dev["total_rmse_deg"] - dev["true_errors"]["total_rmse_deg"]) < 0.35
    doc["devices"]["wb3"]["latency_s"] = {"gyr": "fast"}
    (folder / "manifest.json").write_text(json.dumps(doc))
    with pytest.raises(ImubenchError, match=r"manifest.json: devices.wb3.latency_s.gyr: expected a latency"):
        ev.evaluate(load_session(folder, raw=True), method="physics", estimator="wb3")


def test_physics_refuses_attitude_only_devices(tmp_path_factory):
    folder = simulated_folder(tmp_path_factory, "C", 1)
    with pytest.raises(ImubenchError, match=r"needs raw IMU data, and device\(s\) \['ic3'\]"):
        ev.evaluate(load_session(folder, raw=True), method="physics", estimator="wb3")
    with pytest.raises(ImubenchError, match=r"no device\(s\) \['nosuch'\]"):
        load_session(folder, raw=True, only=["nosuch"])


@pytest.fixture(scope="module")
def trial_b0():
    return ev.Session.from_simulation(simulate(load_trial("B"), 0), ("wb3",))


def test_physics_on_the_virtual_lab_scores_the_whole_error_where_the_fitted_method_hides_it(trial_b0):
    """Trial B with the WB-3 EKF, every sensor error of the default model on: physics recovers the
    gyro's frame (the device frame; its axes are 0.5 deg non-orthogonal) to 0.05 deg, the clock to
    0.3 ms, north to 0.1 deg, its score within 0.1 deg of the true one; the fitted fast method's
    well below it."""
    physics = ev.evaluate(trial_b0, method="physics", estimator="wb3").devices["wb3"]
    fast = ev.evaluate(trial_b0, method="fast", estimator="wb3").devices["wb3"]
    te = physics.truth_error
    assert abs(te.offset_ms) < 0.3 and te.body_deg < 0.05 and te.world_deg < 0.1, te
    true = physics.true_errors.total_rmse_deg
    assert abs(physics.errors.total_rmse_deg - true) < 0.1
    assert fast.errors.total_rmse_deg - true < -0.5  # the fit absorbed the filter's mean error
    assert not any(f.startswith("mag_delay") for f in physics.alignment.flags)  # the declared latencies hold


def test_a_late_magnetometer_is_measured_and_said_not_applied(trial_b0):
    """The WB-3's magnetometer samples made 15 ms late (the field at t - 15 ms stamped t): physics
    measures the delay within 1 ms, flags it with the move of north, and keeps the declared latency."""
    imu = trial_b0.devices["wb3"]
    late = np.column_stack([np.interp(imu.t_s - 0.015, imu.t_s, imu.mag_uT[:, k]) for k in range(3)])
    shifted = ImuSeries(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2, late, frame=imu.frame, source=imu.source, clock=imu.clock)
    latency = trial_b0.latency_s["wb3"]
    m = measure_physics(trial_b0.reference, shifted, latency_s=latency)
    assert m.diagnostics["mag_delay_s"] == pytest.approx(0.015, abs=0.001)
    assert [f for f in m.flags if f.startswith("mag_delay: the magnetometer's samples lag the gyro's by 15.")]
    assert m.diagnostics["latency_s"]["mag"] == parse_latency(latency).mag_s  # said, never applied
    assert abs(measure_physics(trial_b0.reference, imu, latency_s=latency).diagnostics["mag_delay_s"]) < 0.001


@pytest.mark.parametrize("sigmas", [1.5, 4.5])
def test_the_magnetometer_turned_in_the_device_fails_at_three_combined_sigmas(trial_b0, sigmas):
    """docs/sync.md: the gyro's and the magnetometer's frames may differ by 3 times their combined 1-sigma. The WB-3's
    magnetometer turned inside the device by 1.5 and 4.5 of those: the first passes, the second fails ``frames_disagree``
    (a threshold of 5 would pass both; one of 1 would fail both)."""
    imu = trial_b0.devices["wb3"]
    latency = trial_b0.latency_s["wb3"]
    d = measure_physics(trial_b0.reference, imu, latency_s=latency).diagnostics
    sigma = math.hypot(d["gyro_frame_deg"], d["mag_frame_deg"])
    assert d["gyro_to_mag_frame_allowed_deg"] == pytest.approx(3.0 * sigma)
    # turned about the device's z by that many sigmas more than the frames' own difference: whatever its direction, at least that far apart
    turn = rot.to_matrix(rot.from_rotvec(np.radians(sigmas * sigma + d["gyro_to_mag_frame_deg"]) * np.array([0.0, 0.0, 1.0])))
    turned = ImuSeries(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2, imu.mag_uT @ turn.T, frame=imu.frame, source=imu.source, clock=imu.clock)
    m = measure_physics(trial_b0.reference, turned, latency_s=latency)
    between = m.diagnostics["gyro_to_mag_frame_deg"]
    allowed = m.diagnostics["gyro_to_mag_frame_allowed_deg"]
    assert (between > 2.5 * sigma) is (sigmas > 3) and (between < 3.5 * sigma) is (sigmas < 3)  # the turn is where it was put
    assert any(f.startswith("frames_disagree") for f in m.field_failure) is (between > allowed) is (sigmas > 3)


def test_the_gyro_frame_does_not_depend_on_how_the_motion_spreads_over_the_axes():
    """Non-orthogonal gyro axes (a symmetric misalignment of 1 deg: the device frame is the identity)
    and rates spread 10:3:1 over the axes. A Wahba fit (scipy's align_vectors) returns a rotation
    0.5 deg or more from the device frame; physics' frame is within 0.01 deg of it."""
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 120.0, 0.005)
    phases = rng.uniform(0, 2 * np.pi, 3)
    w_ref = np.column_stack([a * np.sin(2 * np.pi * f * t + p) for a, f, p in zip((3.0, 0.9, 0.3), (0.21, 0.33, 0.47), phases)])
    sym = np.radians([[0.0, 1.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 1.0, 0.0]])
    q_body = Rotation.from_rotvec([0.3, -0.2, 1.1]).as_quat(scalar_first=True)  # q_dev_refbody
    m = (np.eye(3) + sym) @ Rotation.from_quat(q_body, scalar_first=True).as_matrix()
    w_dev = w_ref @ m.T + rng.normal(0.0, 0.002, (len(t), 3))
    kabsch = Rotation.align_vectors(w_dev, w_ref)[0]
    assert np.degrees((kabsch * Rotation.from_quat(q_body, scalar_first=True).inv()).magnitude()) > 0.5
    ours = gyro_frame(w_ref, w_dev, np.ones(len(t)))
    assert np.degrees((Rotation.from_matrix(ours) * Rotation.from_quat(q_body, scalar_first=True).inv()).magnitude()) < 0.01


def test_without_misalignment_the_virtual_lab_is_recovered_almost_exactly():
    overrides = parse_overrides(["wb3.misalignment_deg=0", "wb3.mag_bias_uT=0"])
    session = ev.Session.from_simulation(simulate(load_trial("B", overrides), 1), ("wb3",))
    dev = ev.evaluate(session, method="physics", estimator="wb3").devices["wb3"]
    assert dev.truth_error.world_deg < 0.05 and dev.truth_error.body_deg < 0.1 and abs(dev.truth_error.offset_ms) < 0.3
    assert abs(dev.errors.total_rmse_deg - dev.true_errors.total_rmse_deg) < 0.03


@pytest.mark.parametrize(("trial", "single"), [("A", True), ("B", False), ("C", True), ("D", True)])
def test_single_axis_trials_are_told_from_free_rotation(trial, single):
    for seed in (0, 1):
        spread, _ = rotation_axis_spread(ev.Session.from_simulation(simulate(load_trial(trial), seed), ()).reference)
        assert (spread < FastSettings().single_axis_spread) == single, (trial, seed, spread)


@pytest.fixture(scope="module")
def rig_b(tmp_path_factory):
    """A rig calibrated on trial B of seed 5, and trial C of the same rig (seed)."""
    folder = simulated_folder(tmp_path_factory, "B", 5)
    out = tmp_path_factory.mktemp("rig") / "rig.json"
    assert main(["-q", "calibrate", str(folder), "--out", str(out)]) == 0
    return out, simulated_folder(tmp_path_factory, "C", 5)


def test_a_rig_calibration_holds_for_the_rigs_other_recordings(rig_b, tmp_path):
    rig_file, trial_c = rig_b
    doc = json.loads(rig_file.read_text())
    truth = json.loads((trial_c / "truth.json").read_text())
    assert doc["schema"] == "imubench-rig" and set(doc["devices"]) == {"wb3", "ic3"}
    assert abs((doc["north_heading_deg"] - truth["field"]["north_heading_deg"] + 180) % 360 - 180) < 0.1
    assert doc["dip_deg"] == pytest.approx(truth["field"]["inclination_deg"], abs=0.1)
    out = tmp_path / "c.json"
    assert main(["-q", "score", str(trial_c), "--filter", "wb3", "--rig", str(rig_file), "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["align"] == "rig"
    wb3, ic3 = res["devices"]["wb3"], res["devices"]["ic3"]
    assert wb3["alignment"]["q_body_wxyz"] == doc["devices"]["wb3"]["q_body_wxyz"]  # held, not fitted
    assert wb3["truth_error"]["world_deg"] < 0.2 and wb3["truth_error"]["body_deg"] < 1.0 and abs(wb3["truth_error"]["offset_ms"]) < 1.5
    assert abs(wb3["total_rmse_deg"] - wb3["true_errors"]["total_rmse_deg"]) < 0.3
    assert ic3["alignment"]["diagnostics"]["clock_from"].startswith("attitude")
    assert ic3["truth_error"]["world_deg"] < 0.2  # the rig's north in the InertiaCube3's NED convention


def test_a_rig_file_of_another_rig_or_not_a_rig_is_refused(rig_b, tmp_path):
    rig_file, trial_c = rig_b
    session = load_session(trial_c, raw=True)
    doc = json.loads(rig_file.read_text())
    for change, match in ((lambda d: d["devices"].pop("ic3"), "the rig has no device 'ic3'"),
                          (lambda d: d["devices"]["wb3"].update(frame="other_sensor"), "its frame is 'wb3_sensor', the rig's is 'other_sensor'"),
                          (lambda d: d["reference"].update(frame="room_2"), "calibrated against a reference room_2"),
                          (lambda d: d.update(schema="imubench-recording"), "not a rig file"),
                          (lambda d: d.update(up_world=[0, 0]), "not a valid rig file")):
        bad = json.loads(json.dumps(doc))
        change(bad)
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(bad))
        with pytest.raises(ImubenchError, match=match) as err:
            ev.evaluate(session, method="rig", estimator="wb3", options=ev.AlignOptions(rig=load_rig(path)))
        assert "bad.json" in str(err.value)  # every refusal names the rig file it comes from
    with pytest.raises(ImubenchError, match="goes with the method rig, or beside a fitted method"):
        ev.evaluate(load_session(trial_c, raw=True, only=["wb3"]), method="physics", estimator="wb3", options=ev.AlignOptions(rig=load_rig(rig_file)))
    with pytest.raises(ImubenchError, match="needs a rig calibration"):
        ev.evaluate(session, method="rig", estimator="wb3")
    onboard = load_session(reference=str(trial_c / "vicon.csv"), devices=[("wb3", f"{trial_c / 'wb3.can.csv'}#attitude")])
    with pytest.raises(ImubenchError, match="calibrated from its raw data"):
        ev.evaluate(onboard, method="rig", options=ev.AlignOptions(rig=load_rig(rig_file)))


def test_a_rig_round_trips_and_single_axis_recordings_calibrate_only_a_weak_rig(rig_b):
    from imubench.sync.rig import Rig

    rig_file, trial_c = rig_b
    rig = load_rig(rig_file)
    again = Rig.from_dict(json.loads(json.dumps(rig.as_dict())))
    assert json.dumps(again.as_dict()) == json.dumps(rig.as_dict())  # NaN (an unknown uncertainty) never equals itself
    assert np.isfinite(rig.devices["wb3"].body_definition_deg)
    older = rig.as_dict()  # a rig file written before body_definition_deg existed: read as not measured
    del older["devices"]["wb3"]["uncertainty"]["body_definition_deg"]
    assert np.isnan(Rig.from_dict(older).devices["wb3"].body_definition_deg)
    assert rig.weak == () and np.isfinite(rig.tilt_deg) and again.tilt_deg == rig.tilt_deg
    older = rig.as_dict()  # a rig file written before the vertical was measured: its tilt's 1-sigma unknown, nothing weak
    del older["uncertainty"]["tilt_deg"], older["weak"]
    assert np.isnan(Rig.from_dict(older).tilt_deg) and Rig.from_dict(older).weak == ()
    weak = ev.calibrate(load_session(trial_c, raw=True))  # single-axis: listed as weak with why, the 1-sigmas kept
    assert any("turns about one axis" in w for w in weak.weak) and Rig.from_dict(weak.as_dict()).weak == weak.weak
    with pytest.raises(ImubenchError, match="raw device with a magnetometer"):
        ev.calibrate(load_session(trial_c, raw=False))


def test_a_fitted_score_reports_the_absolute_one_beside_it(rig_b):
    """fast on a raw device: physics beside it (the same number as --method physics), the gap between the
    two, and the mean rotation between the two aligned attitudes; per-axis errors undefined where the
    single-axis split is open, defined with the rig's rotations."""
    rig_file, trial_c = rig_b
    trial_b = Path(json.loads(rig_file.read_text())["recording"]).parent  # the rig names its calibration recording
    session_b = load_session(trial_b, raw=True, only=["wb3"])
    fast = ev.evaluate(session_b, method="fast", estimator="wb3").devices["wb3"]
    physics = ev.evaluate(session_b, method="physics", estimator="wb3").devices["wb3"]
    a = fast.absolute
    assert a.method == "physics" and a.errors.total_rmse_deg == physics.errors.total_rmse_deg
    assert a.absorbed_total_deg == pytest.approx(physics.errors.total_rmse_deg - fast.errors.total_rmse_deg, abs=1e-12)
    assert a.absorbed_total_deg > 0.1 and 0.3 < a.absorbed_mean_error_deg < 5.0  # the fit hid the filter's mean error
    assert abs(a.absorbed_mean_error_deg - np.degrees(rot.angle_between(fast.alignment.q_world, physics.alignment.q_world))) < 0.3
    assert fast.as_dict()["absolute"]["total_rmse_deg"] == a.errors.total_rmse_deg  # the JSON reads as before
    rig = load_rig(rig_file)
    session_c = load_session(trial_c, raw=True)
    c = ev.evaluate(session_c, method="fast", estimator="wb3", options=ev.AlignOptions(rig=rig)).devices
    for name in ("wb3", "ic3"):
        assert math.isnan(c[name].errors.rms_roll_deg) and math.isnan(c[name].errors.rms_yaw_deg)  # single-axis, split open
        assert c[name].absolute.method == "rig" and c[name].absolute.errors.rms_yaw_deg > 0  # defined with the rig
    no_rig = ev.evaluate(session_c, method="fast", estimator="wb3").devices["ic3"].absolute
    assert no_rig.method is None and "attitude-only" in no_rig.unavailable


def test_physics_on_real_data_lands_near_the_datasets_own_alignment():
    """BROAD trial 02 (real IMU, OptiTrack), aligned by its authors: q_body identity, no clock offset, ENU with
    north along +y. Physics from the raw sensors finds that, and says it was given no sensor latency."""
    from conftest import BROAD_02

    session = load_session(reference=f"{BROAD_02}#optical", devices=[("imu", f"{BROAD_02}#imu")], raw=True)
    dev = ev.evaluate(session, method="physics", estimator="vqf9d", mask="movement").devices["imu"]
    al = dev.alignment
    assert np.degrees(rot.angle_between(al.q_world, [1.0, 0, 0, 0])) < 0.5 and np.degrees(rot.angle_between(al.q_body, [1.0, 0, 0, 0])) < 1.0
    assert abs(al.offset_s) < 0.01 and abs(al.drift_ppm) < 5.0
    assert abs((al.diagnostics["field_heading_deg"] - 90.0 + 180) % 360 - 180) < 0.5  # magnetic north along +y
    assert any(f.startswith("latency_not_declared") for f in al.flags)
    assert 1.0 < dev.errors.total_rmse_deg < 1.4  # BROAD's own metric with its alignment: 1.38


def test_a_mirror_is_read_only_from_rates_about_three_axes():
    """A single-axis motion looks the same in a mirror through its axis: no seed of noisy single-axis rates
    is called mirrored (their best linear map's determinant is noise about 0), while rates about three axes
    with one gyro axis flipped are, and unflipped are not."""
    rng = np.random.default_rng(11)
    t = np.arange(0.0, 60.0, 0.01)
    r = Rotation.from_rotvec([0.4, -1.2, 0.3]).as_matrix()
    ps = physics.PhysicsSettings()
    for _ in range(20):
        single = np.outer(np.sin(2 * np.pi * 0.3 * t), [0.0, 0.0, 2.0])  # each side with its own noise
        w_ref, w_dev = single + rng.normal(0.0, 0.01, single.shape), single @ r.T + rng.normal(0.0, 0.01, single.shape)
        assert not physics.rate_mismatch(w_ref, w_dev, np.ones(len(t)), ps)
    free = np.column_stack([np.sin(2 * np.pi * f * t + p) for f, p in ((0.21, 0.0), (0.33, 1.0), (0.47, 2.0))])
    dev = free @ r.T + rng.normal(0.0, 0.01, free.shape)
    assert not physics.rate_mismatch(free, dev, np.ones(len(t)), ps)
    flipped = dev * [1.0, 1.0, -1.0]
    assert physics.rate_mismatch(free, flipped, np.ones(len(t)), ps)[0].startswith("rates_mirrored")


def test_the_rotation_nearest_a_linear_map_is_scipys_polar_decomposition(rng):
    """core.wahba: the linear map fitted between noisy vectors, and its nearest rotation, against
    numpy's own least squares and scipy.linalg.polar."""
    from scipy.linalg import polar

    from imubench.core.wahba import linear_map, nearest_rotation

    m = Rotation.from_rotvec(rng.normal(size=3)).as_matrix() @ (np.eye(3) + np.diag([0.01, -0.02, 0.005]) + 0.003)
    x = rng.normal(size=(500, 3))
    y = x @ m.T + [0.1, -0.2, 0.05] + rng.normal(0.0, 1e-3, (500, 3))
    fitted, bias = linear_map(x, y, np.ones(500))
    expected = np.linalg.lstsq(np.hstack([x, np.ones((500, 1))]), y, rcond=None)[0]
    np.testing.assert_allclose(fitted, expected[:3].T, atol=1e-12)
    np.testing.assert_allclose(bias, expected[3], atol=1e-12)
    np.testing.assert_allclose(nearest_rotation(fitted), polar(fitted)[0], atol=1e-12)


def test_the_long_run_covariance_of_correlated_scores_is_known_for_an_ar1_series():
    """:func:`~imubench.sync.clock.bartlett_hac` of an AR(1) series (rho 0.8, unit innovations): without lags the sum of
    squares; with lags well past its correlation time the variance of the series' sum, N / (1 - rho)^2, to 5 %."""
    from scipy.signal import lfilter

    from imubench.sync.clock import bartlett_hac

    rng = np.random.default_rng(11)
    n, rho = 200_000, 0.8
    x = lfilter([1.0], [1.0, -rho], rng.normal(0.0, 1.0, n))
    z = np.column_stack([x, 0.5 * x + rng.normal(0.0, 1.0, n)])
    assert bartlett_hac(z, 0) == pytest.approx(z.T @ z)
    cov = bartlett_hac(z, 200)
    assert cov[0, 0] == pytest.approx(n / (1 - rho) ** 2, rel=0.05)
    assert cov[0, 1] == pytest.approx(0.5 * n / (1 - rho) ** 2, rel=0.05) and cov[0, 1] == cov[1, 0]


def test_the_clocks_1_sigma_covers_its_error_on_the_virtual_lab(trial_b0):
    """Trial B, seed 0: the offset's error (0.024 ms against the truth) within 2 of its stated 1-sigma, the drift's
    likewise; a 1-sigma from windows with the gyro's model held stated 0.010 ms (the error 2.4 of it)."""
    al = ev.evaluate(trial_b0, method="physics", estimator="wb3").devices["wb3"]
    te, u = al.truth_error, al.alignment.uncertainty
    assert abs(te.offset_ms) <= 2 * u["offset_s"] * 1e3 and u["offset_s"] < 1e-4
    assert abs(te.drift_ppm) <= 2 * u["drift_ppm"] and u["drift_ppm"] < 2.0


def test_the_clocks_1_sigma_is_finite_where_the_motion_leaves_axes_unexcited():
    """A single-axis rig whose reference rates about the other two axes are exactly zero: the gyro model's columns for
    them carry no information and are dropped, and the clock still states a finite 1-sigma (an inverse of the singular
    matrix would give none, and the score's 1-sigma would then leave the clock out); the same as where those rates are
    round-off (1e-15 rad/s), which taken for information moved it by 14 %."""
    import dataclasses

    from imubench.sync.physics.clock import clock_sigmas, gyro_clock

    reference, _, imu, _ = rig(single_axis=True)
    s = physics.PhysicsSettings()
    clock = gyro_clock(reference, imu, s, latency_s=0.005)
    wr = clock.rates.wr.copy()
    wr[:, 1:] = 0.0
    exact = dataclasses.replace(clock.rates, wr=wr, dwr=np.gradient(wr, 1.0 / s.rate_hz, axis=0))
    offset, drift = clock_sigmas(exact, clock.fit, s)
    assert np.isfinite(offset) and np.isfinite(drift)
    assert offset == pytest.approx(clock.offset_sigma_s, rel=0.05) and drift == pytest.approx(clock.drift_sigma_ppm, rel=0.05)


def _gyro_fit(residual: np.ndarray, w_ref: np.ndarray):
    from imubench.sync.physics.clock import GyroFit

    n = len(w_ref)
    return GyroFit(0.0, 0.0, np.eye(3), np.zeros(3), np.eye(3), np.zeros(3), np.arange(n) / 100.0, w_ref, w_ref + residual,
                   np.ones(n), float(np.sqrt(np.mean(np.sum(residual**2, axis=1)))))


def test_q_body_model_error_counts_the_residual_beyond_the_noise_at_rest():
    """The model error is the residual the sensors' noise does not explain (the jackknife counts the noise): a residual of
    noise alone, the same at rest and in motion, adds nothing; a gain the model leaves out adds the excess's share."""
    from imubench.sync.physics.body import body_model_error_deg

    rng = np.random.default_rng(3)
    n = 20000
    t = np.arange(n) / 100.0
    w_ref = np.stack([np.sin(0.7 * t), np.cos(1.1 * t), 0.8 * np.sin(0.3 * t + 1.0)], axis=1)
    w_ref[:4000] = 0.0  # 40 s at rest
    noise = rng.normal(scale=0.003, size=(n, 3))
    rest = physics.PhysicsSettings().rest_rate_rad_s
    assert body_model_error_deg(_gyro_fit(noise, w_ref), 10, rest) < 0.1 * body_model_error_deg(_gyro_fit(noise, w_ref), 10, 0.0)
    systematic = 0.02 * w_ref * np.abs(w_ref)  # what a linear model leaves out, nothing at rest
    got = body_model_error_deg(_gyro_fit(noise + systematic, w_ref), 10, rest)
    excess = np.sqrt(np.mean(np.sum((noise + systematic) ** 2, axis=1)) - np.mean(np.sum(noise[:4000] ** 2, axis=1)))
    whole = body_model_error_deg(_gyro_fit(noise + systematic, w_ref), 10, 0.0)  # nothing below a rate of 0: the whole residual
    assert got == pytest.approx(whole * excess / np.sqrt(np.mean(np.sum((noise + systematic) ** 2, axis=1))), rel=1e-9)
    assert 0.5 * whole < got < whole
