"""Errors over time (imubench.measures.over_time) and the statistics beside the RMS, against evo and known processes."""

import dataclasses

import numpy as np
import pytest
from conftest import REPO
from scipy.spatial.transform import Rotation

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.measures.over_time import drift_rate, heading_error_deg, relative_errors_deg, window_pairs

BROAD_07 = REPO / "data" / "broad" / "07_undisturbed_fast_rotation_B.hdf5"


@pytest.fixture(scope="module")
def scored_07(tmp_path_factory):
    """BROAD 07 scored with VQF 9D and the fast method over one minute (evo takes 0.2 ms a pose), windows of 100 and
    1000 samples; its scored samples written as
    two TUM trajectories (reference and aligned device, the same stamps) by imubench's own TUM writer."""
    from imubench.core.series import AttitudeSeries
    from imubench.io import tum
    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    session = load_session(None, reference=f"{BROAD_07}#optical", devices=[("imu", f"{BROAD_07}#imu")], raw=True)
    dev = evaluate(session, method="fast", estimator="vqf9d", windows=("100f", "1000f"), mask=[(20.0, 80.0)]).devices["imu"]
    d = tmp_path_factory.mktemp("tum")
    s = dev.samples
    tum.write(AttitudeSeries(s.t_s, s.q_ref_wxyz, "enu", "body"), d / "ref.tum")
    tum.write(AttitudeSeries(s.t_s, s.q_dev_wxyz, "enu", "body"), d / "est.tum")
    return dev, d / "ref.tum", d / "est.tum"


@pytest.fixture(scope="module")
def evo_pair(scored_07):
    """The two TUM files as evo reads and associates them."""
    from evo.core import sync
    from evo.tools import file_interface

    _, ref, est = scored_07
    return sync.associate_trajectories(file_interface.read_tum_trajectory_file(str(ref)), file_interface.read_tum_trajectory_file(str(est)))


STATS = ("rmse", "mean", "median", "std", "min", "max", "sse")


def test_the_total_errors_statistics_are_evo_apes(scored_07, evo_pair):
    """evo_ape -r angle_deg on the same two TUM files gives the same rmse, mean, median, std, min, max and sse (the
    total error is the angle of q_ref* q_dev, evo's APE rotation angle)."""
    from evo.core import metrics

    dev = scored_07[0]
    ape = metrics.APE(metrics.PoseRelation.rotation_angle_deg)
    ape.process_data(evo_pair)
    theirs = ape.get_all_statistics()
    ours = dev.errors.as_dict()["stats_deg"]["total"]
    assert len(ape.error) == dev.errors.n_samples
    for key in STATS:
        assert ours[key] == pytest.approx(theirs[key], abs=1e-9, rel=1e-12), key


@pytest.mark.parametrize("delta", [100, 1000])
def test_the_relative_errors_are_evo_rpes(scored_07, evo_pair, delta):
    """evo_rpe -r angle_deg --delta N --delta_unit f (consecutive pairs) gives the same pairs and statistics."""
    from evo.core import metrics

    dev = scored_07[0]
    rpe = metrics.RPE(metrics.PoseRelation.rotation_angle_deg, delta=delta, delta_unit=metrics.Unit.frames, all_pairs=False)
    rpe.process_data(evo_pair)
    theirs = rpe.get_all_statistics()
    ours = dev.errors.as_dict()["relative_deg"][f"{delta}f"]
    assert ours["n_pairs"] == len(rpe.error)
    for key in STATS:
        assert ours[key] == pytest.approx(theirs[key], abs=1e-9, rel=1e-9), key


def test_evo_reads_what_estimate_writes_as_tum(tmp_path):
    """`imubench estimate --out x.tum` writes a TUM trajectory that evo reads back as the same attitudes."""
    from evo.tools import file_interface

    from imubench.cli.main import main
    from imubench.estimators import estimate
    from imubench.pipeline.loading import load_imu

    out = tmp_path / "vqf.tum"
    assert main(["-q", "estimate", f"{BROAD_07}#imu", "--filter", "vqf9d", "--out", str(out)]) == 0
    traj = file_interface.read_tum_trajectory_file(str(out))
    att = estimate(load_imu(f"{BROAD_07}#imu")[0], "vqf9d")
    np.testing.assert_array_equal(traj.timestamps, att.t_s)
    assert np.abs(np.abs(np.einsum("ij,ij->i", traj.orientations_quat_wxyz, att.q_wxyz)) - 1).max() < 1e-12
    with pytest.raises(SystemExit):  # a suffix that names no format is refused by the command
        raise SystemExit(main(["-q", "estimate", f"{BROAD_07}#imu", "--filter", "vqf9d", "--out", str(tmp_path / "x.parquet")]))


def test_relative_errors_ignore_a_constant_world_error_and_see_a_wrong_motion():
    """A constant q_world error cancels (the relative error is 0); a device that turns 10 % too far shows it."""
    rng = np.random.default_rng(3)
    rotvec = np.cumsum(rng.normal(0, 0.02, (500, 3)), axis=0)
    ref = Rotation.from_rotvec(rotvec)
    world = Rotation.from_rotvec([0.1, -0.2, 0.3])
    q_ref = ref.as_quat(scalar_first=True)
    i, j = window_pairs(np.arange(500) * 0.01, "50f")
    assert relative_errors_deg(q_ref, (world * ref).as_quat(scalar_first=True), i, j).max() < 1e-9
    # about one fixed axis: the device turns 1.1 times the reference's angle; its relative error is 0.1 times the motion
    angle = np.linspace(0, 2.0, 500)
    q_ref = Rotation.from_rotvec(np.outer(angle, [0, 0, 1])).as_quat(scalar_first=True)
    q_dev = Rotation.from_rotvec(np.outer(1.1 * angle, [0, 0, 1])).as_quat(scalar_first=True)
    err = relative_errors_deg(q_ref, q_dev, i, j)
    assert err == pytest.approx(np.degrees(0.1 * (angle[j] - angle[i])), abs=1e-9)


def test_windows_in_seconds_skip_a_hole_and_follow_evos_pairs_in_samples():
    t = np.concatenate([np.arange(0, 10, 0.01), np.arange(20, 30, 0.01)])  # a 10 s hole (a masked span)
    i, j = window_pairs(t, "1s")
    assert np.all(np.abs(t[j] - t[i] - 1.0) < 0.011)  # no pair spans the hole
    assert len(i) == 18 and (i[1:] == j[:-1]).sum() == 16  # consecutive: each pair starts where the last ended
    ia, ja = window_pairs(t, "1s", all_pairs=True)
    assert len(ia) == 2 * 900 and np.all(np.abs(t[ja] - t[ia] - 1.0) < 0.011)
    i, j = window_pairs(t, "7f")
    assert list(i[:3]) == [0, 7, 14] and np.all(j - i == 7) and j[-1] <= len(t) - 1
    for bad in ("0f", "1.5f", "-1s", "10", "abc"):
        with pytest.raises(ImubenchError, match="expected"):
            window_pairs(t, bad)


def test_the_signed_heading_error_and_its_drift_rate():
    """The signed heading error follows a device turned about the vertical, past 180 deg (unwrapped), whatever its
    tilt error; its drift rate is the slope in deg/min."""
    t = np.arange(0, 600, 0.1)
    yaw = np.radians(-0.4 * t)  # -24 deg/min, 240 deg over the ten minutes
    truth = Rotation.from_euler("ZYX", np.column_stack([np.sin(t / 7), 0.3 * np.cos(t / 5), 0.2 * np.sin(t / 3)]))
    dev = Rotation.from_rotvec(np.outer(yaw, [0, 0, 1])) * Rotation.from_rotvec([0.01, -0.02, 0]) * truth
    h = heading_error_deg(truth.as_quat(scalar_first=True), dev.as_quat(scalar_first=True))
    assert h[-1] == pytest.approx(-240, abs=1.0) and np.abs(np.diff(h)).max() < 1.0
    d = drift_rate(t, h)
    assert d.rate_deg_per_min == pytest.approx(-24.0, abs=0.05)


def test_the_drift_intervals_cover_the_true_rate_at_their_nominal_level():
    """On a process with a known answer (a slope of 0.3 deg/min under correlated AR(1) noise of 1 deg with a 5 s
    correlation time, ten minutes at 10 Hz), the default 95 % moving-block interval holds the true slope in 92-99 % of
    200 recordings (bench/results/known_answers.md measures it on more), and resampling single samples (blocks of
    one sample) would not (under 60 % of 50)."""
    from imubench.measures.known_answers import drift_interval

    assert 0.92 <= drift_interval(200).fraction <= 0.99  # (the draws' percentiles held 0.90: too narrow)
    assert drift_interval(50, block_s=0.1).fraction < 0.6


def test_rest_and_motion_are_told_apart_by_the_references_rate():
    """10 s at rest, 10 s turning at 0.5 rad/s, 10 s at rest (100 Hz): moving exactly in the turn, but for the
    1 s moving mean's half-second at each edge."""
    from imubench.measures.over_time import in_motion

    t = np.arange(0, 30, 0.01)
    angle = 0.5 * np.clip(t - 10, 0, 10)
    q = Rotation.from_rotvec(np.outer(angle, [0, 1, 0])).as_quat(scalar_first=True)
    moving = in_motion(t, q)
    assert not moving[(t < 9.4) | (t > 20.6)].any() and moving[(t > 10.6) & (t < 19.4)].all()


def test_settling_finds_a_known_convergence_and_recovery():
    """A step from 5 to 0.5 deg at 3 s, a 5 deg disturbance from 20 to 25 s: converged at 3 s, one excursion at 20 s
    that recovers in 5 s, each within the half-second moving RMS's reach."""
    from imubench.measures.over_time import settling

    t = np.arange(0, 60, 0.01)
    e = np.where(t < 3, 5.0, 0.5) + np.where((t >= 20) & (t < 25), 4.5, 0.0)
    s = settling(t, e)
    assert s.convergence_s == pytest.approx(3.0, abs=0.25)
    (x,) = s.excursions
    assert x.start_s == pytest.approx(20.0, abs=0.25) and x.recovery_s == pytest.approx(5.0, abs=0.5) and x.peak_deg == pytest.approx(5.0)
    assert settling(t, np.full_like(t, 3.0)).convergence_s is None
    assert settling(t, np.where(t < 50, 0.5, 5.0)).excursions[0].recovery_s is None  # not recovered by the end


def test_settling_read_from_the_rig_lands_on_the_truth_in_the_virtual_lab(tmp_path_factory):
    """The magnet trial (a magnet fixed in the room): the WB-3 EKF's convergence and excursions, scored with the rig
    calibrated on trial B, are the truth's within 0.2 s."""
    from conftest import documented, simulated_folder

    from imubench.pipeline.evaluation import AlignOptions, calibrate, evaluate
    from imubench.pipeline.loading import load_session

    rig = calibrate(load_session(simulated_folder(tmp_path_factory, "B", 0), raw=True))
    dev = evaluate(load_session(simulated_folder(tmp_path_factory, "magnet", 0), raw=True, only=["wb3"]), method="rig",
                   estimator="wb3", options=AlignOptions(rig=rig)).devices["wb3"]
    ours, truth = dev.errors.settling, dev.true_errors.settling
    assert truth.convergence_s is not None and truth.convergence_s > 5  # the field near the magnet keeps it off at first
    assert ours.convergence_s == pytest.approx(truth.convergence_s, abs=0.2)
    assert len(ours.excursions) == len(truth.excursions) >= 1
    for a, b in zip(ours.excursions, truth.excursions):
        assert a.start_s == pytest.approx(b.start_s, abs=0.2)
        assert (a.recovery_s is None) == (b.recovery_s is None)
        if a.recovery_s is not None:
            assert a.recovery_s == pytest.approx(b.recovery_s, abs=0.2)
    # docs/results.md: a fitted alignment absorbs the mean error and puts the convergence early
    fitted = evaluate(load_session(simulated_folder(tmp_path_factory, "magnet", 0), raw=True, only=["wb3"]), method="fast",
                      estimator="wb3").devices["wb3"].errors.settling
    for pattern, value in ((r"puts the WB-3 EKF's convergence at ([\d.]+) s against", fitted.convergence_s),
                           (r"convergence at [\d.]+ s against the truth's ([\d.]+) s", truth.convergence_s)):
        quoted, half_digit = documented("docs/results.md", pattern)
        assert abs(value - quoted) <= half_digit, (pattern, value)


@pytest.mark.parametrize("block_s, level, seed", [(None, 0.95, 0), (12.0, 0.9, 3), (None, 0.99, 7)])
def test_the_drift_interval_is_the_block_bootstrap_it_describes(block_s, level, seed):
    """:func:`drift_rate` against a plain reimplementation of its docstring: the least-squares slope; blocks of
    ``block_s`` (by default an eighth of the span, at least 10 s) drawn with replacement (the same draws: the same
    seed), the line fitted again to each draw's samples; a t interval with blocks less one degrees of freedom on the
    draws' standard deviation (times m / (m - 1) under the root: the blocks' own variance is a sample's); deg per
    minute; the span."""
    from scipy import stats

    rng = np.random.default_rng(5)
    t = np.arange(0.0, 300.0, 0.25) + 17.0
    y = 0.01 * (t - 17.0) + np.cumsum(rng.normal(0.0, 0.05, len(t)))
    d = drift_rate(t, y, block_s=block_s, n_boot=300, level=level, seed=seed)
    slope = np.polyfit(t, y, 1)[0]
    assert d.rate_deg_per_min == pytest.approx(60.0 * slope, rel=1e-9) and d.level == level and d.span_s == pytest.approx(t[-1] - t[0])
    n = len(t)
    block = round((block_s if block_s is not None else max(10.0, (t[-1] - t[0]) / 8.0)) / 0.25)
    n_blocks = int(np.ceil(n / block))
    wrap = np.concatenate([np.arange(n), np.arange(block - 1)])
    starts = np.random.default_rng(seed).integers(0, n, (300, n_blocks))
    draws = np.array([np.polyfit(t[wrap[idx]], y[wrap[idx]], 1)[0]
                      for idx in (np.concatenate([np.arange(s, s + block) for s in row]) for row in starts)])
    half = stats.t.ppf(0.5 + level / 2, n_blocks - 1) * draws.std(ddof=1) * np.sqrt(n_blocks / (n_blocks - 1))
    np.testing.assert_allclose(d.ci_deg_per_min, (60.0 * (slope - half), 60.0 * (slope + half)), rtol=1e-6)


def test_a_drift_over_too_few_blocks_has_no_interval_and_bad_input_is_refused():
    t = np.arange(0.0, 30.0, 0.1)
    y = 0.02 * t
    few = drift_rate(t, y)  # 30 s in 10 s blocks: 3 blocks, under 5
    assert few.rate_deg_per_min == pytest.approx(1.2) and np.isnan(few.ci_deg_per_min).all() and few.span_s == pytest.approx(29.9)
    assert not np.isnan(drift_rate(t, y, block_s=5.0).ci_deg_per_min).any()  # 6 blocks
    four = np.arange(0.0, 40.0, 0.1)
    assert np.isnan(drift_rate(four, 0.02 * four).ci_deg_per_min).all()  # 4 blocks of 10 s: still under 5
    assert np.isnan(drift_rate(t[:2], y[:2]).rate_deg_per_min)
    with pytest.raises(ImubenchError, match="one shape"):
        drift_rate(t, y[:-1])


def test_in_motion_is_the_moving_mean_of_the_references_rate_it_describes():
    """:func:`~imubench.measures.over_time.in_motion` against its docstring, sample by sample: the rate into each sample (the
    angle between consecutive attitudes over their interval; 0 across a hole over 5 median intervals), averaged over
    the ``smooth_s`` window centred on it (cut at the ends), above the threshold (0.1 rad/s by default)."""
    from imubench.core import rotations as rot
    from imubench.measures.over_time import in_motion

    rng = np.random.default_rng(2)
    t = np.cumsum(np.full(1500, 0.02))
    t[700:] += 0.5  # a hole of 25 intervals
    rate = np.abs(0.15 + 0.12 * np.sin(t / 3.0))  # around the threshold
    turned = np.cumsum(rate * 0.02) + np.where(np.arange(1500) >= 700, 3.0, 0.0)  # and 3 rad in the hole: no rate is taken across it
    q = rot.from_rotvec(np.column_stack([turned, np.zeros(1500), np.zeros(1500)]))
    q = q * rng.choice([-1.0, 1.0], (1500, 1))  # either sign of each quaternion
    for threshold, smooth in ((0.1, 1.0), (0.2, 0.5), (0.15, 2.0)):
        got = in_motion(t, q, threshold_rad_s=threshold, smooth_s=smooth)
        dt = np.diff(t)
        step = np.median(dt)
        into = np.where(dt <= 5 * step, rot.angle_between(q[:-1], q[1:]) / dt, 0.0)
        into = np.concatenate([into[:1], into])
        w = max(1, round(smooth / step))
        mean = np.array([into[max(0, i - w // 2):min(len(t), i + w - w // 2)].mean() for i in range(len(t))])
        np.testing.assert_array_equal(got, mean > threshold)
        assert got.any() and not got.all()
    assert np.array_equal(in_motion(t, q), in_motion(t, q, threshold_rad_s=0.1, smooth_s=1.0))  # the documented defaults
    assert in_motion(t[:1], q[:1]).tolist() == [False] and in_motion(t[:0], q[:0]).shape == (0,)


def _pairs_by_loop(t, window, all_pairs):
    """The module docstring's pair rule, one sample at a time: ``Nf``: samples 0, N, 2N, ... each with the next (or every
    (i, i + N)); ``Ts``: each start with the first sample at least T later, unless the gap to it exceeds T by more than
    1.5 median intervals (a hole), consecutively from where the last pair ended (or from every sample)."""
    size = float(window[:-1])
    if window.endswith("f"):
        n = int(size)
        if all_pairs:
            return [(i, i + n) for i in range(len(t) - n)]
        ids = list(range(0, len(t), n))
        return list(zip(ids[:-1], ids[1:]))
    step = float(np.median(np.diff(t)))
    pairs, k = [], 0
    for i in range(len(t)):
        later = next((j for j in range(i, len(t)) if t[j] >= t[i] + size - 1e-6 * step), None)
        whole = later is not None and t[later] - t[i] <= size + 1.5 * step
        if all_pairs:
            if whole:
                pairs.append((i, later))
        elif i == k:
            if later is None:
                break
            if whole:
                pairs.append((i, later))
            k = later
    return pairs


@pytest.mark.parametrize("window", ["1f", "3f", "7f", "0.05s", "0.5s", "1s"])
@pytest.mark.parametrize("all_pairs", [False, True])
def test_window_pairs_are_the_docstrings_pairs_on_irregular_stamps_with_a_hole(window, all_pairs):
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.008, 0.012, size=400))
    t[200:] += 0.8  # a hole of 0.8 s
    i, j = window_pairs(t, window, all_pairs=all_pairs)
    expected = _pairs_by_loop(t, window, all_pairs)
    assert list(zip(i.tolist(), j.tolist())) == expected and len(expected) >= 3
    assert i.dtype == np.intp and j.dtype == np.intp
    assert window_pairs(t[:1], window, all_pairs=all_pairs)[0].size == 0


def test_settling_of_a_stepped_error_to_the_sample():
    """Steps of error (a moving RMS of 5 ms is each sample's own value at 100 Hz): 5 deg for 3 s, settled at 1 deg for
    3 s (converged at 3.00 s), out at 4 deg for 0.5 s, back under for 1 s (shorter than the 2 s hold: not settled), out at
    3 deg, settled from 8 s for 3.5 s, out again at 2.5 deg from 11.5 s to the end (no recovery)."""
    from imubench.measures.over_time import moving_rms, settling

    t = 10.0 + np.arange(1200) * 0.01
    steps = [(3.0, 5.0), (6.0, 1.0), (6.5, 4.0), (7.5, 1.0), (8.0, 3.0), (11.5, 0.5), (12.0, 2.5)]
    e = np.select([t - 10.0 < end for end, _ in steps], [v for _, v in steps])
    np.testing.assert_allclose(moving_rms(t, e, 0.005), e)
    s = settling(t, e, threshold_deg=2.0, hold_s=2.0, smooth_s=0.005)
    assert s.convergence_s == pytest.approx(3.0, abs=1e-9)
    assert [(x.start_s, x.recovery_s, x.peak_deg) for x in s.excursions] == [
        pytest.approx((6.0, 2.0, 4.0), abs=1e-9), (pytest.approx(11.5, abs=1e-9), None, pytest.approx(2.5))]
    assert s.as_dict() == {"threshold_deg": 2.0, "hold_s": 2.0, "smooth_s": 0.005, "min_excursion_s": 0.0, "convergence_s": s.convergence_s,
                           "excursions": [{"start_s": x.start_s, "recovery_s": x.recovery_s, "peak_deg": x.peak_deg} for x in s.excursions]}
    # a higher threshold takes the 2.5 deg tail as settled: no excursion at its end; a hold of 3.2 s is longer than the
    # first settled run
    assert [x.recovery_s is None for x in settling(t, e, threshold_deg=2.6, hold_s=2.0, smooth_s=0.005).excursions] == [False]
    longer = settling(t, e, threshold_deg=2.0, hold_s=3.2, smooth_s=0.005)
    assert longer.convergence_s == pytest.approx(8.0) and [(x.start_s, x.recovery_s) for x in longer.excursions] == [
        (pytest.approx(11.5), None)]  # the first 3 s under the threshold (2.99 s between its samples) no longer hold
    never = settling(t, np.full_like(t, 3.0))
    assert never.convergence_s is None and never.excursions == ()
    assert settling(t, np.full_like(t, 1.0)).convergence_s == 0.0  # settled from the first sample
    at_end = settling(t, np.where(t - 10.0 < 11.0, 3.0, 1.0), hold_s=5.0, smooth_s=0.005)
    assert at_end.convergence_s == pytest.approx(11.0)  # under to the end counts as settled, however short
    assert settling(np.empty(0), np.empty(0)).convergence_s is None
    with pytest.raises(ImubenchError, match="one shape"):
        settling(t, e[:-1])


def test_a_tum_file_in_the_references_frame_scores_as_its_attitude_does(tmp_path):
    """`estimate --frame enu --out x.tum`: the WB-3 EKF's NWU attitude written in ENU (BROAD's reference frame), which a
    tool that reads no frame names (evo) compares as it is; imubench scores it as the CSV it converts itself, to 1e-9 deg.
    Without --frame the TUM file holds the NWU quaternions, 90 deg about up from the reference's axes."""
    from evo.tools import file_interface

    from imubench.cli.main import main
    from imubench.core import earth
    from imubench.core.series import AttitudeSeries
    from imubench.io import read_stream
    from imubench.pipeline import evaluate, load_session

    tum, csv = tmp_path / "wb3.tum", tmp_path / "wb3.csv"
    assert main(["-q", "estimate", f"{BROAD_07}#imu", "--filter", "wb3", "--frame", "enu", "--out", str(tum)]) == 0
    assert main(["-q", "estimate", f"{BROAD_07}#imu", "--filter", "wb3", "--out", str(csv)]) == 0
    enu, nwu = (read_stream(str(f), AttitudeSeries)[0] for f in (tum, csv))
    assert enu.parent.endswith("_enu") and nwu.parent.endswith("_nwu") and "# parent_frame: " + enu.parent in tum.read_text()
    expected = nwu.in_convention("enu")
    named = nwu.in_convention("enu", parent="optical_world")  # as the score names it: after the reference
    assert named.parent == "optical_world" and np.array_equal(named.q_wxyz, expected.q_wxyz)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", enu.q_wxyz, expected.q_wxyz)), 1.0, atol=1e-9)
    np.testing.assert_allclose(rot.rotate(earth.q_between("enu", "nwu"), [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-12)
    traj = file_interface.read_tum_trajectory_file(str(tum))  # what evo reads is the ENU attitude
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", traj.orientations_quat_wxyz, expected.q_wxyz)), 1.0, atol=1e-9)
    totals = [evaluate(load_session(reference=f"{BROAD_07}#optical", devices=[("wb3", str(f))]), method="none",
                       mask="movement").devices["wb3"].errors.total_rmse_deg for f in (tum, csv)]
    assert totals[0] == pytest.approx(totals[1], abs=1e-9) and totals[0] < 10.0
    with pytest.raises(ImubenchError, match="names no convention"):
        dataclasses.replace(nwu, parent="tum_world").in_convention("enu")
    assert earth.renamed("enu", "ned") == "ned" and earth.renamed("a_b_nwu", "enu") == "a_b_enu"


def test_convergence_counts_from_the_filters_first_output_whatever_the_mask():
    """BROAD 07 with VQF 9D as the dataset aligns it: scored over `movement` only, or from 20 s on, the convergence and
    recoveries are those of every sample the filter's output covers (a mask would hide its start-up), while the other
    errors are the mask's."""
    from imubench.pipeline import evaluate, load_session

    session = load_session(reference=f"{BROAD_07}#optical", devices=[("imu", f"{BROAD_07}#imu")], raw=True)
    t0 = float(session.reference.t_s[0])
    runs = [evaluate(session, method="none", estimator="vqf9d", mask=m).devices["imu"].errors
            for m in (None, "movement", [(t0 + 20.0, t0 + 1e6)])]
    assert runs[0].settling is not None and runs[0].settling == runs[1].settling == runs[2].settling
    assert runs[1].n_samples < runs[0].n_samples and runs[2].n_samples < runs[0].n_samples


def test_the_small_measures_against_scipy_and_loops():
    """heading_error_deg is the signed angle about the vertical of q_dev q_ref* (unwrapped past 180 deg); moving_rms a
    centred window by time; relative_errors_deg the angle between the two relative rotations; Drift.as_dict its fields."""
    from imubench.measures.over_time import Drift, moving_rms

    rng = np.random.default_rng(8)
    n = 300
    ref = Rotation.from_rotvec(rng.normal(0, 1.0, (n, 3)))
    heading = np.linspace(0.0, 400.0, n)  # past 180: unwrapped
    tilt = Rotation.from_rotvec(np.column_stack([np.full(n, 0.01), np.zeros(n), np.zeros(n)]))
    dev = Rotation.from_euler("z", heading[:, None], degrees=True) * tilt * ref
    q_ref, q_dev = ref.as_quat(scalar_first=True), dev.as_quat(scalar_first=True)
    q_dev[::7] *= -1.0  # the sign of a quaternion says nothing
    h = heading_error_deg(q_ref, q_dev)
    # the twist of q_dev q_ref* about z: the tilt of 0.01 rad about x moves it by far less than a degree
    np.testing.assert_allclose(h, heading, atol=0.05)
    assert heading_error_deg(q_dev, q_ref)[-1] == pytest.approx(-400.0, abs=0.05)  # the other way round: its sign flips
    t = np.cumsum(rng.uniform(0.005, 0.015, n))
    v = rng.normal(size=n)
    expected = [np.sqrt(np.mean(v[(t >= ti - 0.05) & (t <= ti + 0.05)] ** 2)) for ti in t]
    np.testing.assert_allclose(moving_rms(t, v, 0.1), expected, rtol=1e-12)
    i, j = np.array([0, 5, 10]), np.array([3, 9, 299])
    theirs = ((ref[i].inv() * ref[j]).inv() * (dev[i].inv() * dev[j])).magnitude()
    np.testing.assert_allclose(relative_errors_deg(q_ref, q_dev, i, j), np.degrees(theirs), atol=1e-9)
    d = Drift(1.5, (0.5, 2.5), 0.9, 60.0)
    assert d.as_dict() == {"rate_deg_per_min": 1.5, "ci_deg_per_min": [0.5, 2.5], "level": 0.9, "span_s": 60.0}


def test_a_spike_shorter_than_the_minimum_excursion_is_none_and_the_thresholds_reach_the_json(tmp_path_factory):
    """A 70 ms rise to 2.0007 deg inside a settled stretch: one excursion by default, none with a minimum of 0.1 s (and the
    stretch stays settled across it); through the command line, --settle-deg, --settle-hold, --min-excursion and
    --rest-rad-s land in the result's settling and by_motion, and move them."""
    import json

    from conftest import simulated_folder

    from imubench.cli.main import main
    from imubench.measures.over_time import Thresholds, settling

    t = np.arange(1000) * 0.01
    e = np.where((t > 5.0) & (t < 5.075), 2.0007, 1.0)
    assert [x.start_s for x in settling(t, e, smooth_s=0.005).excursions] == [pytest.approx(5.01)]
    quiet = settling(t, e, smooth_s=0.005, min_excursion_s=0.1)
    assert quiet.convergence_s == 0.0 and quiet.excursions == () and quiet.min_excursion_s == 0.1
    assert len(settling(t, e, smooth_s=0.005, min_excursion_s=0.06).excursions) == 1  # 70 ms is not shorter than 60
    with pytest.raises(ImubenchError, match="rest_rad_s: expected a non-negative number") as info:
        Thresholds(rest_rad_s=-1.0)
    assert info.value.option == "rest_rad_s"
    folder = simulated_folder(tmp_path_factory, "B", 0)
    docs = []
    for extra in ([], ["--settle-deg", "5", "--settle-hold", "1", "--min-excursion", "0.2", "--rest-rad-s", "0.5"]):
        out = tmp_path_factory.mktemp("th") / "s.json"
        assert main(["-q", "score", str(folder), "--only", "wb3", "--filter", "wb3", "--method", "physics", "--json", str(out), *extra]) == 0
        docs.append(json.loads(out.read_text())["devices"]["wb3"])
    default, given = docs
    assert (default["settling"]["threshold_deg"], default["by_motion"]["threshold_rad_s"]) == (2.0, 0.1)
    assert given["settling"] | {"excursions": None, "convergence_s": None} == {
        "threshold_deg": 5.0, "hold_s": 1.0, "smooth_s": 0.5, "min_excursion_s": 0.2, "convergence_s": None, "excursions": None}
    assert given["by_motion"]["threshold_rad_s"] == 0.5
    assert given["by_motion"]["at_rest"]["n_samples"] > default["by_motion"]["at_rest"]["n_samples"]  # more of B turns slower than 0.5
    assert given["total_rmse_deg"] == default["total_rmse_deg"]  # the thresholds decide, they do not score


@pytest.mark.parametrize("name", ["settle_deg", "hold_s", "smooth_s", "min_excursion_s", "rest_rad_s"])
@pytest.mark.parametrize("value", [-0.1, float("inf"), float("nan"), True, "2", None])
def test_every_threshold_refuses_what_is_not_a_non_negative_number_naming_itself(name, value):
    from imubench.measures.over_time import Thresholds

    with pytest.raises(ImubenchError, match=f"{name}: expected a non-negative number, got {value!r}") as info:
        Thresholds(**{name: value})
    assert info.value.option == name


def test_the_settling_level_and_the_moving_rms_width_must_be_positive_the_rest_may_be_zero():
    from imubench.measures.over_time import Thresholds

    for name in ("settle_deg", "smooth_s"):
        with pytest.raises(ImubenchError, match="settle_deg and smooth_s: expected positive numbers") as info:
            Thresholds(**{name: 0.0})
        assert info.value.option == name
    zero = Thresholds(hold_s=0, min_excursion_s=0.0, rest_rad_s=0.0)
    assert (zero.hold_s, zero.min_excursion_s, zero.rest_rad_s) == (0, 0.0, 0.0)
    assert Thresholds(settle_deg=3, smooth_s=1).settle_deg == 3  # integers are numbers


def test_thresholds_settle_by_their_own_levels():
    """Thresholds.settling passes each of its levels to settling(): every one moves the answer here."""
    from imubench.measures.over_time import Thresholds, settling

    t = np.arange(0, 30, 0.01)
    err = np.where(t < 5.0, 6.0, 1.0)
    err[(t > 12.0) & (t < 12.3)] = 5.0  # an excursion of 0.3 s
    for kw in ({}, {"settle_deg": 0.5}, {"hold_s": 20.0}, {"smooth_s": 2.0}, {"min_excursion_s": 0.5}):
        th = Thresholds(**kw)
        assert th.settling(t, err) == settling(t, err, threshold_deg=th.settle_deg, hold_s=th.hold_s, smooth_s=th.smooth_s,
                                                min_excursion_s=th.min_excursion_s)
    answers = {str(kw): Thresholds(**kw).settling(t, err) for kw in ({}, {"settle_deg": 0.5}, {"hold_s": 20.0}, {"min_excursion_s": 0.5})}
    assert len({repr(a) for a in answers.values()}) == len(answers)


def _in_motion_by_loop(t, q, threshold, smooth_s):
    """in_motion's rule written out: the rate into each sample (the first takes the second's; across an interval over 5
    times the median, none), its mean over a window of round(smooth_s / median) samples centred (the extra sample
    after), cut at the ends."""
    n = len(t)
    dt = np.diff(t)
    step = np.median(dt)
    rate = [0.0] * (n - 1)
    for k in range(n - 1):
        angle = float(rot.angle_between(q[k][None], q[k + 1][None])[0])
        rate[k] = angle / dt[k] if dt[k] <= 5 * step else 0.0
    rate = [rate[0]] + rate
    width = max(1, int(round(smooth_s / step)))
    out = []
    for i in range(n):
        lo, hi = max(0, i - width // 2), min(n, i + width - width // 2)
        out.append(sum(rate[lo:hi]) / (hi - lo) > threshold)
    return np.array(out)


@pytest.mark.parametrize("smooth_s", [0.05, 0.3, 1.0])
def test_in_motion_is_its_rule_written_out(smooth_s):
    from imubench.measures.over_time import in_motion

    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.008, 0.012, 400))
    t[250:] += 0.5  # a hole: no rate across it
    w = np.where((t > 1.0) & (t < 2.5), 0.4, 0.0)[:, None] * [0.0, 0.0, 1.0] + rng.normal(0, 0.01, (400, 3))
    q = rot.multiply(Rotation.random(random_state=rng).as_quat(scalar_first=True), rot.from_rotvec(np.cumsum(w * 0.01, axis=0)))
    for threshold in (0.05, 0.2, 0.39):
        np.testing.assert_array_equal(in_motion(t, q, threshold_rad_s=threshold, smooth_s=smooth_s),
                                      _in_motion_by_loop(t, q, threshold, smooth_s))
    assert in_motion(t[:1], q[:1]).tolist() == [False] and in_motion(t[:0], q[:0]).tolist() == []


def _moving_rms_by_loop(t, v, width_s):
    return np.array([np.sqrt(np.mean(v[(t >= ti - width_s / 2) & (t <= ti + width_s / 2)] ** 2)) for ti in t])


def _settling_by_loop(t, e, threshold, hold, smooth_s, min_excursion):
    """The module docstring's settling written out sample by sample."""
    n = len(t)
    s = _moving_rms_by_loop(t, e, smooth_s)
    under = [bool(x <= threshold) for x in s]
    if min_excursion > 0:
        i = 0
        while i < n:
            if not under[i]:
                j = i
                while j < n and not under[j]:
                    j += 1
                if j < n and t[j] - t[i] < min_excursion:
                    for k in range(i, j):
                        under[k] = True
                i = j
            else:
                i += 1
    runs, a = [], 0
    for i in range(1, n + 1):
        if i == n or under[i] != under[a]:
            runs.append((a, i))
            a = i
    settled = [under[a] and (t[b - 1] - t[a] >= hold or b == n) for a, b in runs]
    if True not in settled:
        return None, []
    first = settled.index(True)
    out, k = [], first + 1
    while k < len(runs):
        a = runs[k][0]
        later = [j for j in range(k + 1, len(runs)) if settled[j]]
        end = runs[later[0]][0] if later else n
        out.append((t[a] - t[0], (t[end] - t[a]) if later else None, max(s[a:end])))
        if not later:
            break
        k = later[0] + 1
    return t[runs[first][0]] - t[0], out


@pytest.mark.parametrize("seed", range(6))
def test_settling_is_its_rule_written_out(seed):
    """Random errors that rise and fall through the threshold (spikes, short dips, long stretches, holes in the stamps):
    the convergence and every excursion (start, recovery, peak) as the rule written out gives them, for several levels."""
    from imubench.measures.over_time import moving_rms, settling

    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.02, 0.06, 700))
    t[400:] += 1.5  # a hole in the stamps
    level = np.repeat(rng.choice([0.5, 1.5, 3.0, 6.0], 35), 20)
    e = level + rng.normal(0, 0.3, 700)
    np.testing.assert_allclose(moving_rms(t, e, 0.5), _moving_rms_by_loop(t, e, 0.5), rtol=1e-9)
    for threshold, hold, smooth_s, min_exc in ((2.0, 2.0, 0.5, 0.0), (1.0, 0.5, 0.2, 0.0), (2.0, 2.0, 0.5, 1.0), (4.0, 5.0, 1.0, 0.3)):
        got = settling(t, e, threshold_deg=threshold, hold_s=hold, smooth_s=smooth_s, min_excursion_s=min_exc)
        conv, exc = _settling_by_loop(t, e, threshold, hold, smooth_s, min_exc)
        assert (got.threshold_deg, got.hold_s, got.smooth_s, got.min_excursion_s) == (threshold, hold, smooth_s, min_exc)
        if conv is None:
            assert got.convergence_s is None and got.excursions == ()
            continue
        assert got.convergence_s == pytest.approx(conv, abs=1e-12)
        assert len(got.excursions) == len(exc)
        for x, (start, recovery, peak) in zip(got.excursions, exc):
            assert x.start_s == pytest.approx(start, abs=1e-12) and x.peak_deg == pytest.approx(peak, rel=1e-9)
            assert (x.recovery_s is None) == (recovery is None) and (recovery is None or x.recovery_s == pytest.approx(recovery, abs=1e-12))


def test_settling_refuses_mismatched_input_and_says_never_when_it_never_settles():
    from imubench.measures.over_time import settling

    with pytest.raises(ImubenchError, match=r"one shape, got \(3,\) and \(2,\)"):
        settling([0.0, 1.0, 2.0], [1.0, 1.0])
    with pytest.raises(ImubenchError, match="one shape"):
        settling(np.zeros((2, 2)), np.zeros((2, 2)))
    assert settling([], []).convergence_s is None
    t = np.arange(0, 10, 0.01)
    assert settling(t, np.full(len(t), 5.0)).convergence_s is None
    short = np.where(t < 9.0, 5.0, 1.0)  # under only for the last second: settled, because it lasts to the end
    conv = settling(t, short, hold_s=2.0).convergence_s
    assert 9.0 < conv < 9.25 and conv == pytest.approx(_settling_by_loop(t, short, 2.0, 2.0, 0.5, 0.0)[0], abs=1e-12)
