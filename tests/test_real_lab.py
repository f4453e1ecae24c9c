"""The real lab's failure modes: BROAD's real recordings (little rotation, a magnet near the path, a clock
half a mocap frame off), gross input mistakes, jittered stamps, and the virtual lab's trials of each."""

import dataclasses
import json
import math

import h5py
import numpy as np
import pytest
from conftest import REPO, simulated_folder

from imubench.cli.main import main
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.io import broad
from imubench.pipeline import evaluation as ev
from imubench.pipeline.loading import delayed, load_rig, load_session
from imubench.sync import physics
from imubench.sync.physics.method import RIG_ADVICE

BROAD = {k: REPO / "data" / "broad" / name for k, name in (
    ("02", "02_undisturbed_slow_rotation_B.hdf5"), ("07", "07_undisturbed_fast_rotation_B.hdf5"),
    ("10", "10_undisturbed_slow_translation_A.hdf5"), ("30", "30_disturbed_stationary_magnet_C.hdf5"))}
DELAY = 1.0 / 240.0


@pytest.fixture(scope="module")
def broad_sessions():
    out = {}
    for key, path in BROAD.items():
        rec = broad.read(path)
        out[key] = ev.Session(rec.streams["optical"], {"imu": rec.streams["imu"]}, attribution=(broad.ATTRIBUTION,))
    return out


@pytest.fixture(scope="module")
def broad_rig(broad_sessions):
    """A rig calibrated on BROAD 02 (undisturbed slow rotation), its clock corrected by 1/240 s."""
    s = broad_sessions["02"]
    return ev.calibrate(dataclasses.replace(s, reference=delayed(s.reference, DELAY)))


def _score(session, method, estimator="vqf9d", **options):
    return ev.evaluate(session, method=method, estimator=estimator, options=ev.AlignOptions(**options), mask="movement").devices["imu"]


def test_broad_optical_stream_is_a_twohundredfortieth_of_a_second_early(broad_sessions):
    """Physics' clock on every shipped BROAD trial is 1/240 s (half a 120 Hz frame) from the files' own, and 0 once
    the documented correction is applied; the reader says so as a finding of the reference."""
    for key, session in broad_sessions.items():
        clock = physics.gyro_clock(session.reference, session.devices["imu"])
        assert abs(clock.offset_s + DELAY) < 3e-4, key
        fixed = physics.gyro_clock(delayed(session.reference, DELAY), session.devices["imu"])
        assert abs(fixed.offset_s) < 3e-4, key
    loaded = load_session(reference=f"{BROAD['02']}#optical", devices=[("imu", f"{BROAD['02']}#imu")], raw=True)
    assert [f.check for f in loaded.findings] == ["reference_clock"] and loaded.findings[0].stream == "reference"
    moved = load_session(reference=f"{BROAD['02']}#optical", devices=[("imu", f"{BROAD['02']}#imu")], raw=True, reference_delay_s=DELAY)
    np.testing.assert_allclose(moved.reference.t_s, loaded.reference.t_s + DELAY)
    assert "applied" in moved.findings[0].message


def test_physics_on_broad_is_right_or_fails_naming_why(broad_sessions):
    """Undisturbed rotation: within 0.3 deg of the dataset's alignment (clock corrected). Little rotation (10): north
    not identified. A magnet near the path (30): the field is disturbed, the frames disagree. Failures tell the fix."""
    for key, filters in (("02", ("vqf9d", "wb3")), ("07", ("vqf9d",))):
        s = dataclasses.replace(broad_sessions[key], reference=delayed(broad_sessions[key].reference, DELAY))
        for est in filters:
            got, claim = _score(s, "physics", est), _score(s, "none", est)
            assert got.status == "ok" and abs(got.errors.total_rmse_deg - claim.errors.total_rmse_deg) < 0.3, (key, est)
    ten = _score(broad_sessions["10"], "physics")
    assert ten.status == "failed" and any(r.startswith("north_not_identified") for r in ten.alignment.failure)
    assert ten.alignment.failure[-1] == RIG_ADVICE and "score this one with that rig" in RIG_ADVICE
    thirty = _score(broad_sessions["30"], "physics")
    reasons = [r.split(":")[0] for r in thirty.alignment.failure]
    assert thirty.status == "failed" and "field_disturbed" in reasons and "frames_disagree" in reasons
    # a 6D estimator needs no north: the magnet does not fail its q_body and tilt
    assert _score(broad_sessions["30"], "physics", "vqf6d").status == "ok"


def test_q_body_against_the_datasets_frame_needs_the_other_sensors_spread(broad_sessions, broad_rig):
    """BROAD's body frame is not the gyro's: the gyro frame's own 1-sigma (its jackknife and a model error of the gyro
    fit's residual) holds it within 2 of it, and physics' second figure, how far the other sensors put the frame (the
    larger of the accelerometer's tilt at rest and the magnetometer's frame), covers it with the first on both
    undisturbed trials; the rig carries its calibration's."""
    stated = {}
    for key in ("02", "07"):
        s = dataclasses.replace(broad_sessions[key], reference=delayed(broad_sessions[key].reference, DELAY))
        al = _score(s, "physics").alignment
        stated[key] = al.uncertainty["body_definition_deg"]
        u, d = al.uncertainty, al.diagnostics
        assert u["body_definition_deg"] == max(d["gravity_to_vertical_deg"], d["gyro_to_mag_frame_deg"]), key
        distance = float(np.degrees(rot.angle_between(al.q_body, [1.0, 0.0, 0.0, 0.0])))  # the dataset's q_body: the identity
        assert distance <= 2 * u["body_deg"], key
        assert distance <= np.hypot(u["body_deg"], u["body_definition_deg"]), key
    assert broad_rig.devices["imu"].body_definition_deg == pytest.approx(stated["02"])  # the rig calibrated on 02
    rig_scored = _score(broad_sessions["07"], "rig", rig=broad_rig).alignment
    assert rig_scored.uncertainty["body_definition_deg"] == broad_rig.devices["imu"].body_definition_deg


def test_the_rig_scores_the_failure_cases_and_flags_the_magnet(broad_sessions, broad_rig):
    """The rig from 02 scores every shipped trial within 0.3 deg of the dataset's alignment, or fails naming the
    rig's uncertainty it would carry into the score (10, of another session: A against 02's B)."""
    for key, session in broad_sessions.items():
        s = dataclasses.replace(session, reference=delayed(session.reference, DELAY))
        result = ev.evaluate(s, method="rig", estimator="vqf9d", options=ev.AlignOptions(rig=broad_rig), mask="movement")
        got, claim = result.devices["imu"], _score(s, "none")
        assert abs(got.errors.total_rmse_deg - claim.errors.total_rmse_deg) < 0.3, key
        assert got.status == "ok" or [f.split(":")[0] for f in got.alignment.failure] == ["alignment_uncertain", "fix"], key
        assert got.score_sigma is not None and got.score_sigma.total_deg < 0.6, key
        assert abs(got.alignment.offset_s) < 5e-4, key  # the corrected clock
        magnetic = [f for f in result.health if f.check == "magnetic_disturbance"]
        assert bool(magnetic) == (key == "30"), key
        assert any(f.startswith("field_disturbed") for f in got.alignment.flags) == (key == "30"), key
        # judged by what repeats where the device returns: the magnet's part large and significant, the room's own small
        d = got.alignment.diagnostics
        assert d["field_variation_against"] == "at revisited positions", key
        limit = physics.PhysicsSettings().max_room_field_deg
        if key == "30":
            assert d["field_room_fixed_deg"] > 1.5 * limit and d["field_room_fixed_z"] >= physics.PhysicsSettings().room_field_sigmas
        else:
            assert d["field_room_fixed_deg"] < 0.8 * limit, key


def test_a_recording_that_does_not_identify_the_rig_calibrates_only_a_weak_one(broad_sessions, broad_rig, tmp_path):
    """Little rotation (10): the rig is weak, north's 1-sigma named against the tolerance; `imubench calibrate` refuses it
    (exit 3, no file) unless --accept-weak, and every score with it carries its 1-sigma and fails the score's gate. A
    magnet near the path (30): the field is not one fixed field, so no rig at all."""
    weak = ev.calibrate(broad_sessions["10"])
    assert [w.split(": ")[1].split(" has")[0] for w in weak.weak] == ["north"] and weak.north_deg > 2.0
    assert f"a 1-sigma of {weak.north_deg:.2f} deg (at most 1)" in weak.weak[0]
    with pytest.raises(ImubenchError, match="cannot calibrate a rig"):
        ev.calibrate(broad_sessions["30"])
    spec = (f"{BROAD['10']}#optical", f"imu={BROAD['10']}#imu")
    assert main(["-q", "calibrate", "--reference", spec[0], "--device", spec[1], "--out", str(tmp_path / "weak.json")]) == 3
    assert not (tmp_path / "weak.json").exists()
    assert main(["-q", "calibrate", "--reference", spec[0], "--device", spec[1], "--out", str(tmp_path / "weak.json"), "--accept-weak"]) == 0
    kept = load_rig(tmp_path / "weak.json")
    assert kept.weak == weak.weak and kept.north_deg == pytest.approx(weak.north_deg)
    s = dataclasses.replace(broad_sessions["02"], reference=delayed(broad_sessions["02"].reference, DELAY))
    scored = _score(s, "rig", rig=kept)
    assert scored.status == "failed" and scored.alignment.failure[0].startswith("alignment_uncertain")
    assert "north (q_world's heading), 1-sigma" in scored.alignment.failure[0]
    assert any(f.startswith("rig_weak") for f in scored.alignment.flags)
    assert _score(s, "rig", rig=broad_rig).status == "ok"


def _replaced(session, *, q=None, gyr=None):
    ref, imu = session.reference, session.devices["imu"]
    return ev.Session(dataclasses.replace(ref, q_wxyz=ref.q_wxyz if q is None else q),
                      {"imu": dataclasses.replace(imu, gyr_rad_s=imu.gyr_rad_s if gyr is None else gyr)})


@pytest.mark.parametrize("mistake", ["xyzw", "conjugate", "gyro_xy_swapped", "gyro_z_flipped"])
@pytest.mark.parametrize("method", ["physics", "fast", "none"])
def test_gross_input_mistakes_fail_every_method_naming_the_cause(broad_sessions, mistake, method):
    s = broad_sessions["02"]
    q, g = s.reference.q_wxyz, s.devices["imu"].gyr_rad_s
    bad = {"xyzw": lambda: _replaced(s, q=q[:, [1, 2, 3, 0]]), "conjugate": lambda: _replaced(s, q=rot.conjugate(q)),
           "gyro_xy_swapped": lambda: _replaced(s, gyr=g[:, [1, 0, 2]]), "gyro_z_flipped": lambda: _replaced(s, gyr=g * [1, 1, -1])}[mistake]()
    dev = _score(bad, method)  # with none nothing is fitted, but the raw gyro still checks the reference
    assert dev.status == "failed"
    assert any("rates_mirrored" in r or "rates_disagree" in r for r in dev.alignment.failure), dev.alignment.failure
    assert any("quaternions in another order" in r for r in dev.alignment.failure)


def test_the_good_recording_passes_the_gross_error_check(broad_sessions):
    clock = physics.gyro_clock(broad_sessions["02"].reference, broad_sessions["02"].devices["imu"])
    assert clock.failure == ()


@pytest.mark.parametrize("estimator", ["vqf9d", "madgwick", "mahony", "imufusion"])
def test_fixed_rate_filters_take_jittered_stamps(broad_sessions, estimator):
    """0.3 ms of host-stamp jitter on a 3.5 ms interval: the filter runs at the stamps' fitted rate, says so, and
    scores within 0.01 deg of the same log with regular stamps."""
    s = broad_sessions["02"]
    imu = s.devices["imu"].window(20000, 30000)  # 35 s of the motion: the ahrs filters run in Python
    s = dataclasses.replace(s, devices={"imu": imu})
    jittered = dataclasses.replace(imu, t_s=imu.t_s + np.random.default_rng(0).normal(0.0, 3e-4, len(imu.t_s)))
    regular = ev.evaluate(s, method="none", estimator=estimator, mask="movement").devices["imu"]
    shaky = ev.evaluate(dataclasses.replace(s, devices={"imu": jittered}), method="none", estimator=estimator, mask="movement").devices["imu"]
    assert abs(shaky.errors.total_rmse_deg - regular.errors.total_rmse_deg) < 0.01
    assert "fitted to its jittered stamps" in shaky.attitude.source and "jittered" not in regular.attitude.source


def test_stamps_that_are_not_one_rate_are_still_refused(broad_sessions):
    from imubench.estimators import get

    imu = broad_sessions["02"].devices["imu"].window(0, 2000)
    t = imu.t_s.copy()
    t[1000:] += 0.5 * np.arange(1000) * (t[1] - t[0])  # the rate changes by half mid-way: not stamp noise
    with pytest.raises(ImubenchError, match="fixed sample rate"):
        get("vqf9d")(dataclasses.replace(imu, t_s=t))


# --- the audit ---------------------------------------------------------------------------------------------


def test_audit_finds_broads_clock_and_an_injected_error(tmp_path):
    """`imubench audit` on the four shipped trials: the 1/240 s within 0.3 ms; a copy with its IMU 6 samples (21 ms)
    late and one with its optical attitude turned by 2 deg are found as such."""
    late, turned = tmp_path / "late.hdf5", tmp_path / "turned.hdf5"
    for path in (late, turned):
        path.write_bytes(BROAD["02"].read_bytes())
    with h5py.File(late, "r+") as f:
        for name in ("imu_gyr", "imu_acc", "imu_mag"):
            f[name][...] = np.roll(f[name][()], 6, axis=0)
    with h5py.File(turned, "r+") as f:
        q = f["opt_quat"][()]
        seen = np.isfinite(q).all(axis=1)
        q[seen] = rot.multiply(q[seen], rot.from_rotvec([0.0, math.radians(2.0), 0.0]))
        f["opt_quat"][...] = q
    out = tmp_path / "audit"
    assert main(["-q", "audit", *map(str, BROAD.values()), str(late), str(turned), "--out", str(out)]) == 0
    doc = json.loads((out / "audit.json").read_text())
    rows = {r["recording"]: {p["name"]: p for p in r["parameters"]} for r in doc["recordings"]}
    for key, path in BROAD.items():
        assert abs(rows[path.stem]["offset"]["deviation"] + DELAY * 1e3) < 0.3
        assert rows[path.stem]["offset"]["verdict"] == "differs"
    assert doc["summary"]["offset"]["recordings"] == 6 and doc["summary"]["offset"]["differs"] == 6
    assert abs(rows["late"]["offset"]["deviation"] + (6 / 285.714 + DELAY) * 1e3) < 0.5  # its stamps 21 ms late: t_ref - t_dev -21 ms
    assert abs(rows["turned"]["q_body"]["deviation"] - 2.0) < 0.5 and rows["turned"]["q_body"]["verdict"] == "differs"
    assert rows["02_undisturbed_slow_rotation_B"]["q_body"]["verdict"] == "agrees"
    assert rows["30_disturbed_stationary_magnet_C"]["north"]["verdict"] == "not identified"
    assert {"audit.csv", "audit.md", "audit.png", "audit.pdf"} <= {p.name for p in out.iterdir()}


# --- the virtual lab's failure modes -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def rig_from_b(tmp_path_factory):
    folder = simulated_folder(tmp_path_factory, "B", 3)
    rig_file = tmp_path_factory.mktemp("rig") / "rig.json"
    assert main(["-q", "calibrate", str(folder), "--out", str(rig_file)]) == 0
    return load_rig(rig_file)


def _sim_score(folder, method, rig=None, estimator="wb3"):
    session = load_session(folder, raw=True, only=["wb3"])
    result = ev.evaluate(session, method=method, estimator=estimator, options=ev.AlignOptions(rig=rig))
    return result, result.devices["wb3"]


@pytest.mark.parametrize("trial, reason", [("lowrot", "north_not_identified"), ("magnet", "field_disturbed"), ("iron", "hard_iron_changed"),
                                           ("translation", "north_not_identified")])
def test_failure_mode_trials_fail_physics_loudly_and_the_rig_scores_them(tmp_path_factory, rig_from_b, trial, reason):
    folder = simulated_folder(tmp_path_factory, trial, 3)
    _, dev = _sim_score(folder, "physics")
    assert dev.status == "failed" and any(r.startswith(reason) for r in dev.alignment.failure)
    result, rigged = _sim_score(folder, "rig", rig_from_b)
    assert rigged.status == "ok"
    assert abs(rigged.errors.total_rmse_deg - rigged.true_errors.total_rmse_deg) < 0.03  # the rig's rotations, not this trial's
    if trial in ("magnet", "iron"):
        assert any(f.check == "magnetic_disturbance" for f in result.health)
    if trial in ("lowrot", "translation"):  # the field seen from one side: its offset held at the prior, and the world's tilt level
        np.testing.assert_allclose(dev.alignment.diagnostics["hard_iron_uT"], 0.0, atol=1e-6)
        assert any(f.startswith("field_axis_unobservable: 3 direction(s)") for f in dev.alignment.flags)
        assert any(f.startswith("tilt_not_identified") for f in dev.alignment.flags)


def test_a_translated_trial_carries_the_frame_and_its_accelerometer_feels_it(tmp_path_factory):
    """The virtual lab's hand-carried trial: the markers move with the frame (sinusoids of 0.3 m per axis), the accelerometer
    reads the carried acceleration in its own frame, the gyro does not see it."""
    from imubench.sim import load_trial, simulate

    carried, still = (simulate(load_trial("translation", overrides), 2) for overrides in (None, {"motion": {"x": {"amplitude_m": 1e-9},
                                                                                                           "y": {"amplitude_m": 1e-9},
                                                                                                           "z": {"amplitude_m": 1e-9}}}))
    moved = carried.truth.markers_m["V0"] - still.truth.markers_m["V0"]
    assert 0.1 < np.abs(moved).max() <= 2 * 0.3 + 1e-9  # sinusoids of 0.3 m in all, from where they start
    np.testing.assert_allclose(carried.truth.sites["wb3"].gyr_rad_s, still.truth.sites["wb3"].gyr_rad_s, atol=1e-12)
    t = carried.truth.t_s
    a_world = np.gradient(np.gradient(moved, t, axis=0), t, axis=0)  # the carried acceleration, world frame
    felt = carried.truth.sites["wb3"].acc_m_s2 - still.truth.sites["wb3"].acc_m_s2
    r = rot.to_matrix(carried.truth.sites["wb3"].q_world_site)
    inner = slice(10, -10)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", r, felt)[inner], a_world[inner], atol=2e-3)


def test_an_attached_magnet_is_found_where_it_was_attached(tmp_path_factory):
    folder = simulated_folder(tmp_path_factory, "iron", 3)
    session = load_session(folder, raw=True, only=["wb3"])
    m = physics.measure_physics(session.reference, session.devices["wb3"], latency_s=session.latency_s["wb3"])
    start, end = m.field_spans_s[0]
    assert abs(start - 25.0) < 5.0 and end > 45.0  # windows of 5 s
    assert m.diagnostics["mag_offset_change_uT"] == pytest.approx(np.linalg.norm([6.0, -4.0, 3.0]), rel=0.2)


def test_gap_filled_reference_spans_are_found_within_a_tenth_of_a_second(tmp_path_factory):
    folder = simulated_folder(tmp_path_factory, "gapfill", 3)
    truth = json.loads((folder / "truth.json").read_text())["reference"]
    result, dev = _sim_score(folder, "physics")
    found = [f for f in result.health if f.check == "reference_rate"]
    assert len(found) == 1 and found[0].maskable
    spans = found[0].spans_s
    for a, b in truth["filled_spans_s"]:
        assert any(abs(a - x) < 0.1 and abs(b - y) < 0.1 for x, y in spans), (a, b, spans)
    filled = [f for f in result.health if f.check == "gap_filled"]  # the fill's own signature in the markers: exact
    assert len(filled) == 1 and filled[0].maskable
    for (a, b), (x, y) in zip(truth["filled_spans_s"], filled[0].spans_s):
        assert abs(a - x) < 0.02 and abs(b - y) < 0.02
    glitches = [f for f in result.health if f.check == "glitch"]
    a, b = truth["swapped_spans_s"][0]
    assert glitches and any(abs(a - x) < 0.1 and abs(b - y) < 0.1 for x, y in glitches[0].spans_s)
    masked = ev.evaluate(load_session(folder, raw=True, only=["wb3"]), method="physics", estimator="wb3", mask_unhealthy=True)
    assert all(f.masked for f in masked.health if f.check == "reference_rate")
    assert masked.devices["wb3"].errors.n_samples < dev.errors.n_samples


def test_a_magnet_in_the_room_is_in_the_truth_and_varies_with_position(tmp_path_factory):
    from imubench.sim import load_trial, simulate

    sim = simulate(load_trial("magnet"), seed=3)
    clean = simulate(load_trial("B"), seed=3)
    extra = np.linalg.norm(sim.truth.sites["wb3"].mag_uT - clean.truth.sites["wb3"].mag_uT, axis=1)
    dist = np.linalg.norm(sim.truth.sites["wb3"].pos_m - [0.35, 0.0, 1.2], axis=1)
    assert extra.max() > 2.0 and np.corrcoef(extra, dist**-3)[0, 1] > 0.99  # a dipole: 1 / r^3
    np.testing.assert_array_equal(sim.truth.sites["wb3"].gyr_rad_s, clean.truth.sites["wb3"].gyr_rad_s)


def _lag_s(t, w, t_true, w_true):
    """The delay of the rates ``w`` at ``t`` against the true rates (least squares on their time derivative), seconds."""
    dw = np.gradient(w_true, t_true, axis=0)
    ref = np.column_stack([np.interp(t, t_true, w_true[:, k]) for k in range(3)])
    slope = np.column_stack([np.interp(t, t_true, dw[:, k]) for k in range(3)])
    ok = np.isfinite(w).all(axis=1)
    return float(-np.sum((w[ok] - ref[ok]) * slope[ok]) / np.sum(slope[ok] ** 2))


def test_a_120hz_reference_upsampled_by_slerp_keeps_physics_clock_and_a_backward_difference_lags_half_a_frame():
    """BROAD's case in the virtual lab: Vicon at 120 Hz, SLERP-upsampled to 285.714 Hz. Physics' clock stays within 0.1
    ms of the truth, and the rate it fits has no lag; a backward-difference optical rate stored at the later sample (as
    qmt's syncOptImu has it) lags half a 120 Hz frame, so a change that brought it in would be caught here."""
    from imubench.core.markers import to_attitude
    from imubench.core.rates import body_rates
    from imubench.core.resample import slerp
    from imubench.sim import load_trial, parse_overrides, simulate

    trial = load_trial("B", parse_overrides(["vicon.rate_hz=120", "wb3.clock.offset_s=0.3", "wb3.clock.drift_ppm=0"]))
    sim = simulate(trial, seed=3)
    truth = sim.truth_document()["devices"]["wb3"]
    ref120 = to_attitude(sim.vicon)
    ref = slerp(ref120, np.arange(ref120.t_s[0], ref120.t_s[-1], 1.0 / 285.714)).series
    clock = physics.gyro_clock(ref, sim.wb3, latency_s=sim.declared_latency()["wb3"])
    assert abs(clock.offset_s - truth["offset_s"]) < 1e-4
    t_true = sim.truth.t_s
    w_true = rot.angular_rate(t_true, sim.truth.q_world_lframe, frame="child")
    ps = physics.PhysicsSettings()
    tr, wr = body_rates(ref, ref.t_s[0], ps.rate_hz, ps.smooth_s, ps.max_interval_s)
    assert abs(_lag_s(tr, wr, t_true, w_true)) < 1e-4
    q = ref120.q_wxyz
    backward = rot.to_rotvec(rot.multiply(rot.conjugate(q[:-1]), q[1:])) / np.diff(ref120.t_s)[:, None]  # frame k-1 -> k, at k
    assert abs(_lag_s(ref120.t_s[1:], backward, t_true, w_true) - 1.0 / 240.0) < 3e-4


# --- damaged inputs (issue 22, point 9) --------------------------------------------------------------------


def test_a_symlink_loop_in_a_recording_folder_is_an_error_not_a_traceback(tmp_path, capsys):
    (tmp_path / "x").symlink_to("y")
    (tmp_path / "y").symlink_to("x")
    (tmp_path / "manifest.json").write_text(json.dumps({"schema": "imubench-recording", "schema_version": 1, "reference": {"file": "x"},
                                                        "devices": {"imu": {"file": "x", "kind": "raw-imu"}}}))
    assert main(["score", str(tmp_path), "--filter", "vqf9d", "--method", "physics"]) == 2
    assert "cannot be resolved" in capsys.readouterr().err
    # the same loop named as a file: the project's error naming it, as reference or device, of every format
    for args in (["--reference", str(tmp_path / "x"), "--device", f"imu={BROAD['02']}#imu", "--filter", "vqf9d"],
                 ["--reference", f"{BROAD['02']}#optical", "--device", f"imu={tmp_path / 'x'}"],
                 ["--reference", f"{tmp_path / 'x'}#optical", "--device", f"imu={tmp_path / 'y'}#imu", "--filter", "vqf9d"]):
        assert main(["score", *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith("imubench: error: ") and "Traceback" not in err and str(tmp_path) in err and "loop" in err.lower()


def test_real_files_as_they_come_are_scored_with_findings(broad_sessions, tmp_path):
    """What a real mocap export holds: a stamp given twice, quaternions of norm 0.964 (rounded, or the exporter's own
    interpolation), IMU stamps a host read late (up to 11.5 ms at a 6 ms median): scored, each said in the data health;
    a quaternion 20 % off unit norm is still refused, naming its line."""
    from imubench.io import attitude_csv, imu_csv

    s = broad_sessions["02"]
    imu = s.devices["imu"].window(0, 30000)
    ref = s.reference.subset(s.reference.t_s <= imu.t_s[-1])
    attitude_csv.write(ref, tmp_path / "ref.csv")
    lines = (tmp_path / "ref.csv").read_text().splitlines(keepends=True)
    header = next(i for i, line in enumerate(lines) if line.startswith("t_s"))
    body = lines[header + 1:]
    scaled = [",".join([c[0], *(f"{0.964 * float(v):.9g}" if v else v for v in c[1:5]), *c[5:]]) + "\n"
              for c in (line.rstrip("\n").split(",") for line in body)]
    scaled.insert(5000, scaled[4999])  # one stamp twice
    (tmp_path / "ref.csv").write_text("".join(lines[: header + 1] + scaled))
    rng = np.random.default_rng(7)
    late = rng.uniform(0.0, 0.0115, len(imu.t_s)) * (rng.random(len(imu.t_s)) < 0.2)  # a host's read, late now and then
    t = np.maximum.accumulate(np.arange(len(imu.t_s)) * 0.006 + late) + np.arange(len(imu.t_s)) * 1e-6  # in order, as it stamps them
    imu_csv.write(dataclasses.replace(imu, t_s=imu.t_s[0] + t), tmp_path / "imu.csv")
    result = ev.evaluate(load_session(reference=str(tmp_path / "ref.csv"), devices=[("imu", str(tmp_path / "imu.csv"))], raw=True),
                         method="fast", estimator="vqf9d")
    found = {f.check: f for f in result.health}
    assert "1 sample(s) repeat the stamp before them, the first at sample 5000" in found["duplicated_stamps"].message
    assert "quaternion(s) have a norm off 1" in found["quaternion_norm"].message and "0.964" in found["quaternion_norm"].message
    assert found["jitter"].stream == "imu (raw)" and "from one rate's line at 6.001 ms intervals" in found["jitter"].message
    assert result.devices["imu"].errors.n_samples > 1000
    cells = scaled[7000].rstrip("\n").split(",")
    scaled[7000] = ",".join([cells[0], "0.8", "0", "0", "0", *cells[5:]]) + "\n"
    (tmp_path / "ref.csv").write_text("".join(lines[: header + 1] + scaled))
    with pytest.raises(ImubenchError, match=r"norm 1 \+- 0.1 as a file holds it\), got norm 0.8") as err:
        attitude_csv.read(tmp_path / "ref.csv")
    assert err.value.line == header + 2 + 7000


def test_a_manifest_with_a_key_given_twice_is_refused_naming_the_line(tmp_path):
    from imubench.io.manifest import read_manifest

    (tmp_path / "manifest.json").write_text('{"schema": "imubench-recording", "schema_version": 1,\n "reference": {"file": "a.csv"},\n'
                                            ' "devices": {"imu": {"file": "b.csv"},\n "imu": {"file": "a.csv"}}}\n')
    with pytest.raises(ImubenchError, match="'imu' is given twice") as err:
        read_manifest(tmp_path)
    assert err.value.line == 4


def test_a_broad_file_with_integer_sensor_data_is_refused(tmp_path):
    bad = tmp_path / "counts.hdf5"
    bad.write_bytes(BROAD["02"].read_bytes())
    with h5py.File(bad, "r+") as f:
        gyr = np.round(f["imu_gyr"][()] * 1000).astype(np.int16)
        del f["imu_gyr"]
        f["imu_gyr"] = gyr
    with pytest.raises(ImubenchError, match="imu_gyr.*floating-point.*int16"):
        broad.read(bad)


def test_a_blank_line_inside_vicon_data_is_refused_naming_it(tmp_path_factory, tmp_path):
    from imubench.io import vicon_csv

    folder = simulated_folder(tmp_path_factory, "static", 1)
    lines = (folder / "vicon.csv").read_text().splitlines(keepends=True)
    cut = len(lines) // 2
    (tmp_path / "vicon.csv").write_text("".join(lines[:cut] + ["\n"] + lines[cut:]))
    with pytest.raises(ImubenchError, match="blank line inside the Trajectories data") as err:
        vicon_csv.read(tmp_path / "vicon.csv")
    assert err.value.line == cut + 1


def test_batch_params_for_an_estimator_the_grid_does_not_run_are_refused(tmp_path):
    from imubench.experiments.batch import load_config

    config = tmp_path / "grid.toml"
    config.write_text('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["fast"]\n[params]\nvqf9d = [{tauAcc = 2.0}]\n')
    with pytest.raises(ImubenchError, match=r"params: \['vqf9d'\] name no estimator the grid runs"):
        load_config(config)


@pytest.mark.parametrize("mistake", ["reference xyzw", "reference conjugated", "device xyzw"])
def test_attitude_only_pairs_with_a_quaternion_mistake_fail_the_fast_method(broad_sessions, mistake):
    """Without a raw gyro the fast method refits the pair with each common mistake undone: one that explains it
    far better fails the fit, naming it; the correct pair passes."""
    from imubench import estimators

    s = broad_sessions["02"]
    att = estimators.estimate(s.devices["imu"], "vqf9d")
    good = ev.evaluate(ev.Session(s.reference, {"imu": att}), method="fast", mask="movement").devices["imu"]
    assert good.status == "ok" and not any(r.startswith("permutation") for r in good.alignment.failure)
    ref, dev = s.reference, att
    if mistake.startswith("reference"):
        ref = dataclasses.replace(ref, q_wxyz=ref.q_wxyz[:, [1, 2, 3, 0]] if "xyzw" in mistake else rot.conjugate(ref.q_wxyz))
    else:
        dev = dataclasses.replace(dev, q_wxyz=dev.q_wxyz[:, [1, 2, 3, 0]])
    bad = ev.evaluate(ev.Session(ref, {"imu": dev}), method="fast", mask="movement").devices["imu"]
    assert bad.status == "failed" and any(r.startswith("permutation") for r in bad.alignment.failure)


@pytest.mark.parametrize("mistake", ["reference xyzw", "reference conjugated", "another trial's attitude"])
def test_method_none_tests_the_claim_that_the_files_are_aligned(broad_sessions, mistake):
    """--method none (the user says the files are aligned) tests it: the rotations that best align the scored pairs lie
    within a few degrees of the identity for the dataset's own alignment (VQF's mean heading error), and a reference
    read as x, y, z, w, a conjugated one, or another trial's attitude under the device fail the device (exit 3), the
    first two naming the mistake."""
    from imubench import estimators

    s = broad_sessions["02"]
    att = estimators.estimate(s.devices["imu"], "vqf9d")
    good = ev.evaluate(ev.Session(s.reference, {"imu": att}), method="none", mask="movement").devices["imu"]
    assert good.status == "ok" and (good.alignment is None or not good.alignment.failure)
    ref, dev = s.reference, att
    if mistake == "another trial's attitude":
        other = estimators.estimate(broad_sessions["07"].devices["imu"], "vqf9d")
        dev = dataclasses.replace(other, t_s=other.t_s - other.t_s[0] + att.t_s[0])
    else:
        ref = dataclasses.replace(ref, q_wxyz=ref.q_wxyz[:, [1, 2, 3, 0]] if "xyzw" in mistake else rot.conjugate(ref.q_wxyz))
    bad = ev.evaluate(ev.Session(ref, {"imu": dev}), method="none", mask="movement").devices["imu"]
    assert bad.status == "failed" and bad.alignment.failure[0].startswith("claim_wrong"), bad.alignment
    if mistake != "another trial's attitude":  # the mistake is named among what explains the pair
        assert f"the reference's quaternions read as {'x, y, z, w order' if 'xyzw' in mistake else 'conjugated'}" in bad.alignment.failure[0]


def test_method_none_says_which_frames_it_assumed_to_be_one(broad_sessions):
    from imubench import estimators

    s = broad_sessions["02"]
    att = dataclasses.replace(estimators.estimate(s.devices["imu"], "vqf9d"), parent="tum_world")
    dev = ev.evaluate(ev.Session(s.reference, {"imu": att}), method="none", mask="movement").devices["imu"]
    assert dev.frame_conversion.startswith("assumed:") and "'tum_world'" in dev.frame_conversion
    declared = ev.evaluate(ev.Session(s.reference, {"imu": estimators.estimate(s.devices["imu"], "vqf9d")}), method="none").devices["imu"]
    assert declared.frame_conversion is None  # vqf_enu against enu: one convention, nothing assumed


def test_a_fitted_method_is_flagged_where_physics_finds_the_field_disturbed(tmp_path_factory, broad_sessions):
    folder = simulated_folder(tmp_path_factory, "iron", 3)
    _, dev = _sim_score(folder, "fast", estimator="vqf9d")
    assert any(f.startswith("magnetic_disturbance") for f in dev.alignment.flags)
    clean = _score(broad_sessions["02"], "fast")
    assert not any(f.startswith("magnetic_disturbance") for f in clean.alignment.flags)
    assert any(f.startswith("magnetic_disturbance") for f in _score(broad_sessions["30"], "fast").alignment.flags)
