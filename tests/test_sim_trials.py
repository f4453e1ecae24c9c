"""Trial files, motion profiles and earth frames of the virtual lab."""

import math

import numpy as np
import pytest

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.sim.motion import PEAK_RATE_FACTOR, Sines, Swings, joint_motion, plan_swings
from imubench.sim.trial import builtin_trials, load_trial, parse_overrides

PAPER_TRIALS = {"A": (100.0, 100.0, "roll", 45), "B": (50.0, 100.0, None, None), "C": (40.0, 200.0, "roll", 18), "D": (40.0, 200.0, "pitch", 17)}


@pytest.mark.parametrize("name", sorted(PAPER_TRIALS))
def test_paper_trials_are_as_the_paper_describes(name):
    duration, rate, axis, count = PAPER_TRIALS[name]
    trial = load_trial(name)
    assert trial.duration_s == duration and trial.config["vicon"]["rate_hz"] == rate
    if axis is None:  # free rotation: every joint moves
        assert set(trial.profiles) == {"yaw", "pitch", "roll"} and all(isinstance(p, Sines) for p in trial.profiles.values())
    else:
        assert list(trial.profiles) == [axis] and trial.profiles[axis].count == count


def test_swing_profile_is_smooth_consistent_and_within_its_ranges(rng):
    t = np.arange(0, 100.0, 0.001)
    spec = Swings(45, (math.radians(30), math.radians(90)), (math.radians(60), math.radians(300)))  # a little slow to fit: scaled
    plan = plan_swings(spec, 3.0, 98.0, np.random.default_rng(20261214))  # the draws the rng fixture gives
    assert 1 < plan.rate_scale < 1.5
    qpos, qvel, qacc = joint_motion(t, {"roll": spec}, initial_rad=(0.1, 0.0, 0.0), active_s=(3.0, 98.0), rng=rng)
    assert (qpos[:, 0] == 0.1).all() and (qvel[:, :2] == 0).all()
    roll, w, a = qpos[:, 2], qvel[:, 2], qacc[:, 2]
    # the derivatives are the derivatives (central differences, O(dt^2))
    np.testing.assert_allclose(np.gradient(roll, t)[1:-1], w[1:-1], atol=1e-3)
    np.testing.assert_allclose(np.gradient(w, t)[1:-1], a[1:-1], atol=2e-2)
    # continuous angular acceleration: no jump larger than what the jerk allows in 1 ms
    assert np.abs(np.diff(a)).max() < 0.05 * np.abs(a).max()
    assert (roll[t < 3.0] == 0).all() and (roll[t > 98.0] == 0).all()
    # 45 rotations out and back, alternating sign, peak rates inside the range
    moving = np.abs(roll) > 1e-9
    starts = np.flatnonzero(moving[1:] & ~moving[:-1])
    assert len(starts) == 45
    assert math.degrees(np.abs(w).max()) <= 300.0 * plan.rate_scale + 1e-6 and math.degrees(np.abs(roll).max()) <= 90.0 + 1e-6
    np.testing.assert_allclose(np.abs(w).max(), plan.peak_rate_rad_s.max(), rtol=1e-4)
    signs = np.sign([roll[s + 50] for s in starts])
    assert (signs[::2] > 0).all() and (signs[1::2] < 0).all()


def test_peak_rate_factor_is_the_maximum_of_the_swing_rate():
    u = np.linspace(0, np.pi, 200001)
    assert abs((4 * np.sin(u) ** 3 * np.cos(u) * np.pi).max() - PEAK_RATE_FACTOR) < 1e-9


def test_sines_start_and_end_at_rest(rng):
    t = np.arange(0, 30.0, 0.001)
    spec = Sines(4, math.radians(60), (0.1, 0.8), ramp_s=2.0)
    qpos, qvel, qacc = joint_motion(t, {"yaw": spec}, initial_rad=(0.0, 0.0, 0.0), active_s=(2.0, 28.0), rng=rng)
    still = (t <= 2.0) | (t >= 28.0)
    assert np.abs(qpos[still]).max() < 1e-12 and np.abs(qvel[still]).max() < 1e-12 and np.abs(qacc[still]).max() < 1e-9
    np.testing.assert_allclose(np.gradient(qvel[:, 0], t)[1:-1], qacc[1:-1, 0], atol=5e-3)
    assert np.abs(qpos[:, 0]).max() <= math.radians(60) + 1e-9


def test_a_motion_that_cannot_fit_is_an_error():
    trial = load_trial("C", parse_overrides(["motion.roll.peak_rate_deg_s=[5.0, 6.0]"]))
    t = np.arange(0, trial.duration_s, 0.001)
    with pytest.raises(ImubenchError, match="18 swings .* do not fit in 36.0 s: they would need rates"):
        joint_motion(t, dict(trial.profiles), initial_rad=trial.initial_rad, active_s=trial.active_s, rng=np.random.default_rng(0))


def test_overrides_and_user_trial_files(tmp_path):
    trial = load_trial("A", parse_overrides(["wb3.gyro_noise_lsb=2", "vicon.occlusion_rate_hz=0.5", "ic3.mounting=[1,0,0,0]"]))
    assert trial.config["wb3"]["gyro_noise_lsb"] == 2.0 and trial.config["vicon"]["occlusion_rate_hz"] == 0.5
    assert trial.config["ic3"]["mounting"] == [1, 0, 0, 0]
    assert load_trial("A").config["wb3"]["gyro_noise_lsb"] == 1.0  # overrides do not leak into the defaults
    mine = tmp_path / "spin.toml"
    mine.write_text('description = "mine"\nduration_s = 20.0\n[wb3]\nrate_hz = 100.0\n[motion.yaw]\nkind = "swings"\ncount = 3\namplitude_deg = [10.0, 20.0]\npeak_rate_deg_s = [50.0, 60.0]\n')
    t = load_trial(mine)
    assert t.name == "spin" and t.config["wb3"]["rate_hz"] == 100.0 and t.profiles["yaw"].count == 3


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("duration_s = 10.0\n[wb3]\nrate_hzz = 1.0\n", r"bad\.toml: unknown key 'wb3\.rate_hzz'"),
        ("duration_s = 10.0\n[wb3]\nrate_hz = \"fast\"\n", r"bad\.toml: wb3\.rate_hz = 'fast': expected a finite number"),
        ("duration_s = 10.0\n[wb3]\ngyro_range_deg_s = [1.0]\n", "expected a list of 3 numbers"),
        ("duration_s = 10.0\n[motion.roll]\nkind = \"spin\"\n", "expected \"swings\" or \"sines\""),
        ("duration_s = 10.0\n[motion.twist]\nkind = \"sines\"\n", r"unknown keys \['twist'\]"),
        ("duration_s = -1.0\n", "duration_s must be positive"),
        ("duration_s = 10.0\n[motion.roll]\nkind = \"swings\"\ncount = 2\namplitude_deg = [9.0, 1.0]\npeak_rate_deg_s = [1.0, 2.0]\n", "low <= high"),
        ("duration_s = [\n", "not valid TOML"),
    ],
)
def test_bad_trial_files_name_the_file_and_the_key(tmp_path, text, match):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(ImubenchError, match=match):
        load_trial(bad)


def test_unknown_trial_lists_the_builtin_ones():
    assert {"A", "B", "C", "D", "pitch90", "static"} <= set(builtin_trials())
    with pytest.raises(ImubenchError, match=r"no trial 'Z'.*'A', 'B'"):
        load_trial("Z")


@pytest.mark.parametrize("heading_deg", [0.0, 37.0, 200.0])
def test_earth_frames_see_the_field_in_their_own_convention(heading_deg):
    h, inc, b = math.radians(heading_deg), math.radians(49.0), 46.0
    field = earth.field_world_uT(b, inc, h)
    bh, bv = b * math.cos(inc), b * math.sin(inc)  # horizontal, downward
    expected = {"enu": [0, bh, -bv], "ned": [bh, 0, bv], "nwu": [bh, 0, -bv]}
    for conv, v in expected.items():
        q = earth.q_world_earth(conv, h)
        np.testing.assert_allclose(rot.rotate(rot.conjugate(q), field), v, atol=1e-12)
        up = {"enu": [0, 0, 1], "ned": [0, 0, -1], "nwu": [0, 0, 1]}[conv]
        np.testing.assert_allclose(rot.rotate(rot.conjugate(q), [0, 0, 1.0]), up, atol=1e-12)
    assert earth.convention_of("vqf_enu") == "enu" and earth.convention_of("ic3_earth_ned") == "ned" and earth.convention_of("x") is None
    with pytest.raises(ImubenchError, match="unknown earth frame convention"):
        earth.q_world_earth("xyz", 0.0)


def test_trial_a_draws_its_swings_on_every_seed():
    """45 swings whose mean length exceeds the trial fit on about 2 % of draws: every seed must still find one."""
    from imubench.sim.simulate import rng_for

    trial = load_trial("A")
    t = np.arange(0.0, trial.duration_s, 0.01)
    for seed in range(40):
        qpos, _, _ = joint_motion(t, dict(trial.profiles), initial_rad=trial.initial_rad, active_s=trial.active_s, rng=rng_for(seed, "motion"))
        assert np.isfinite(qpos).all()


def _distinct_motions() -> list[str]:
    """The built-in trials, one per motion (the failure-mode trials repeat trial B's and differ elsewhere)."""
    seen, out = set(), []
    for name in builtin_trials():
        trial = load_trial(name)
        key = (repr(sorted(trial.profiles.items())), trial.initial_rad.tobytes() if hasattr(trial.initial_rad, "tobytes") else repr(trial.initial_rad),
               repr(trial.active_s), trial.duration_s)
        if key not in seen:
            seen.add(key)
            out.append(name)
    return out


@pytest.mark.parametrize("name", _distinct_motions())
def test_every_seed_of_every_builtin_trial_gives_its_motion(name):
    """1,000 seeds of each trial: the motion is drawn without rejection, so every seed gives one, the swings
    fit the active time, and the amplitudes and (unscaled) peak rates follow the laws the trial states."""
    from scipy import stats

    from imubench.sim.motion import MAX_BUSY, Swings, joint_motion, plan_swings
    from imubench.sim.simulate import rng_for

    trial = load_trial(name)
    t = np.linspace(0.0, trial.duration_s, 2001)
    amps, rates = [], []
    for seed in range(1000):
        qpos, qvel, qacc = joint_motion(t, dict(trial.profiles), initial_rad=trial.initial_rad, active_s=trial.active_s,
                                        rng=rng_for(seed, "motion"))
        assert np.isfinite(qpos).all() and np.isfinite(qvel).all()
        if not all(isinstance(p, Swings) for p in trial.profiles.values()):
            continue  # sines: the motion above is all there is to check
        rng = rng_for(seed, "motion")
        for joint in ("yaw", "pitch", "roll"):  # the joints draw from one generator, in this order
            spec = trial.profiles.get(joint)
            if spec is None:
                continue
            plan = plan_swings(spec, *trial.active_s, rng)
            assert plan.duration_s.sum() <= MAX_BUSY * (trial.active_s[1] - trial.active_s[0]) + 1e-9
            assert (plan.start_s >= trial.active_s[0]).all() and plan.start_s[-1] + plan.duration_s[-1] <= trial.active_s[1] + 1e-9
            amps.append((np.abs(plan.amplitude_rad) - spec.amplitude_rad[0]) / np.ptp(spec.amplitude_rad))
            lo, hi = np.log(spec.peak_rate_rad_s)
            rates.append((np.log(plan.peak_rate_rad_s / plan.rate_scale) - lo) / (hi - lo))
    if amps:
        assert stats.kstest(np.concatenate(amps), "uniform").pvalue > 1e-3
        assert stats.kstest(np.concatenate(rates), "uniform").pvalue > 1e-3
