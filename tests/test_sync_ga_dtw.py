"""GA+DTW: the DTW kernel against dtaidistance, the warp path, and a small GA round trip."""

import numpy as np
import pytest
from dtaidistance import dtw_ndim
from scipy.spatial.transform import Rotation

from imubench.core import rotations as rot
from imubench.core.markers import to_attitude
from imubench.sim import load_trial, simulate
from imubench.sim.devices import Clock, ideal_device, poll_times
from imubench.sync.dtw_kernel import band_path, batch_cost, batch_fitness
from imubench.sync.ga_dtw import GaDtwSettings, align_ga_dtw

IDENTITY = np.array([[1.0, 0.0, 0.0, 0.0]])


def smooth_pair(rng, n=400, lag_s=0.04):
    t = np.arange(n) / 100
    def traj(tt):
        return rot.from_rotvec(np.column_stack([0.3 * np.sin(3 * tt), 0.2 * np.cos(2 * tt), 0.1 * tt]))
    return traj(t), rot.multiply(traj(t - lag_s), rot.from_rotvec(rng.normal(0, 0.01, (n, 3))))


@pytest.mark.parametrize(("band", "cut_a", "cut_b"), [(3, 0, 0), (10, 0, 0), (50, 0, 0), (10, 7, 0), (50, 0, 30)])
def test_kernel_equals_dtaidistance(rng, band, cut_a, cut_b):
    a, b = smooth_pair(rng)
    assert (np.einsum("ij,ij->i", a, b) > 0).all()  # same hemisphere: |p - q| is the sign-correct distance here
    a, b = a[: len(a) - cut_a], b[: len(b) - cut_b]  # unequal lengths: rows clipped at both ends of the band
    ours = batch_cost(a, b, IDENTITY, IDENTITY, band, 1.0)[0]  # symmetric1, as dtaidistance
    theirs = dtw_ndim.distance(a, b, window=band + 1, use_c=True) ** 2  # its window excludes |i - j| = window
    assert ours == pytest.approx(theirs, rel=1e-12)


def _symmetric2_by_hand(a, b, band):
    """The banded symmetric2 DTW cost written from its textbook recursion (Sakoe & Chiba 1978): D(0, 0) = 2 d, a
    diagonal step adds 2 d, a horizontal or vertical one d; d = 2 - 2 |<p, q>| (the quaternions' squared chordal
    distance, sign-free); cells with |i - j| > band unreachable."""
    n, m = len(a), len(b)
    d = 2.0 - 2.0 * np.abs(a @ b.T)
    D = np.full((n, m), np.inf)
    for i in range(n):
        for j in range(max(0, i - band), min(m, i + band + 1)):
            if i == j == 0:
                D[i, j] = 2 * d[i, j]
                continue
            D[i, j] = min(D[i - 1, j - 1] + 2 * d[i, j] if i and j else np.inf,
                          D[i - 1, j] + d[i, j] if i else np.inf, D[i, j - 1] + d[i, j] if j else np.inf)
    return D[-1, -1]


@pytest.mark.parametrize(("band", "cut_b"), [(4, 0), (12, 0), (12, 9)])
def test_the_production_step_pattern_equals_its_recursion_with_a_rotation(rng, band, cut_b):
    """The GA's fitness (symmetric2, the diagonal weighted 2) with q_world and q_body applied, against the recursion
    written out here and scipy's rotations: the kernel's own band_path is not the reference."""
    a, b = smooth_pair(rng, n=150)
    b = b[: len(b) - cut_b]
    A = Rotation.random(3, random_state=rng)
    B = Rotation.random(3, random_state=rng)
    costs = batch_cost(a, b, A.as_quat(scalar_first=True), B.as_quat(scalar_first=True), band, 2.0)
    for k in range(3):
        rotated = (A[k] * Rotation.from_quat(b, scalar_first=True) * B[k]).as_quat(scalar_first=True)
        assert costs[k] == pytest.approx(_symmetric2_by_hand(a, rotated, band), rel=1e-10)


def test_sign_flips_do_not_change_the_distance(rng):
    a, b = smooth_pair(rng)
    flipped = b * rng.choice([-1.0, 1.0], (len(b), 1))
    np.testing.assert_allclose(batch_cost(a, flipped, IDENTITY, IDENTITY, 10, 2.0), batch_cost(a, b, IDENTITY, IDENTITY, 10, 2.0), rtol=1e-12)


def test_batch_rotation_and_path_agree(rng):
    a, b = smooth_pair(rng)
    A = Rotation.random(37, random_state=rng).as_quat(scalar_first=True)  # not a multiple of the block size
    B = Rotation.random(37, random_state=rng).as_quat(scalar_first=True)
    costs = batch_cost(a, b, A, B, 8, 2.0)
    for k in (0, 17, 36):
        rotated = rot.multiply(rot.multiply(A[k], b), B[k])
        path, total = band_path(a, rotated, 8)
        assert total == pytest.approx(costs[k], rel=1e-9)
        steps = np.diff(path, axis=0)
        assert (path[0] == 0).all() and (path[-1] == len(a) - 1).all() and ((steps >= 0) & (steps <= 1)).all()
        assert (np.abs(path[:, 0] - path[:, 1]) <= 8).all()
        diag = (steps.sum(axis=1) == 2)
        d2 = 2 - 2 * np.abs(np.einsum("ij,ij->i", a[path[:, 0]], rotated[path[:, 1]]))
        assert (d2[1:] * np.where(diag, 2.0, 1.0)).sum() + 2 * d2[0] == pytest.approx(total, rel=1e-9)
    assert batch_fitness(a, b, A[:1], B[:1], 8)[0] == pytest.approx(np.sqrt(costs[0] / (2 * len(a))))


def test_ga_dtw_recovers_the_rotations_of_a_free_rotation(rng):
    sim = simulate(load_trial("B"), 1)
    ref = to_attitude(sim.vicon)
    ref = ref.subset((ref.t_s > 3) & (ref.t_s < 23))  # 20 s keep the test quick
    q_world = rot.from_rotation(Rotation.random(random_state=rng))
    q_body = rot.from_rotation(Rotation.random(random_state=rng))
    clock = Clock(0.9, 50.0, 0.001)
    t = poll_times(sim.trial.config["ic3"], sim.trial.duration_s, clock.rate, rng)
    dev = ideal_device(sim.truth, t, q_world, q_body, clock, np.radians(0.3), rng)
    result = align_ga_dtw(ref, dev, GaDtwSettings())  # the paper's 500 x 200 (smaller runs can stall in a local minimum)
    al = result.alignment
    # docs/sync.md (bench/ga_dtw_rate.py): rotations 0.038-0.056 deg (medians), the offset 0.3 ms (median), 2.2 ms at worst; 2x each
    assert np.degrees(rot.angle_between(al.q_world, q_world)) < 0.12 and np.degrees(rot.angle_between(al.q_body, q_body)) < 0.12
    assert abs(al.offset_s - clock.to_reference()[0]) < 4.5e-3  # the warp-implied clock: coarse
    assert al.diagnostics["evaluations"] == 500 + 200 * 250 and al.method == "ga-dtw"
    assert all(0 < al.uncertainty[k] < 1 for k in ("world_deg", "body_deg", "offset_s"))
    assert (np.diff(result.best_fitness) <= 1e-15).all()  # elitism: the best never gets worse
    assert len(result.path_t_ref_s) == len(result.path_t_dev_s) > len(ref) * 0.9


def test_early_abandoning_returns_exact_costs_or_inf_above_the_threshold(rng):
    a, b = smooth_pair(rng, n=600)
    A = Rotation.random(64, random_state=rng).as_quat(scalar_first=True)
    B = Rotation.random(64, random_state=rng).as_quat(scalar_first=True)
    A[:20] = B[:20] = [1.0, 0, 0, 0]  # some good candidates among the bad
    full = batch_cost(a, b, A, B, 10, 2.0)
    threshold = float(np.quantile(full, 0.3))
    early = batch_cost(a, b, A, B, 10, 2.0, threshold)
    kept = np.isfinite(early)
    assert (early[kept] == full[kept]).all()  # what it returns is the full evaluation's cost, bit for bit
    assert (full[~kept] > threshold).all() and (~kept).sum() >= 16  # and it abandons only what cannot survive
    assert kept[full <= threshold].all()


def test_early_abandoning_leaves_the_ga_exactly_as_it_was():
    """The same seed gives the same winner, survivors' history and clock with and without early abandoning."""
    sim = simulate(load_trial("B"), 2)
    ref = to_attitude(sim.vicon)
    ref = ref.subset((ref.t_s > 3) & (ref.t_s < 13))
    rng = np.random.default_rng(5)
    q_world, q_body = (rot.from_rotation(Rotation.random(random_state=rng)) for _ in range(2))
    clock = Clock(0.4, 20.0, 0.001)
    dev = ideal_device(sim.truth, poll_times(sim.trial.config["ic3"], sim.trial.duration_s, clock.rate, rng), q_world, q_body,
                       clock, np.radians(0.3), rng)
    runs = [align_ga_dtw(ref, dev, GaDtwSettings(population=120, generations=40, early_abandon=flag)) for flag in (False, True)]
    full, early = runs
    np.testing.assert_array_equal(early.alignment.q_world, full.alignment.q_world)
    np.testing.assert_array_equal(early.alignment.q_body, full.alignment.q_body)
    np.testing.assert_array_equal(early.best_fitness, full.best_fitness)
    assert (early.alignment.offset_s, early.alignment.drift_ppm) == (full.alignment.offset_s, full.alignment.drift_ppm)
    np.testing.assert_array_equal(early.path_t_ref_s, full.path_t_ref_s)


def test_the_fitness_runs_at_most_at_its_rate_and_reports_progress():
    sim = simulate(load_trial("B"), 3)
    ref = to_attitude(sim.vicon)
    ref = ref.subset(ref.t_s < 12)
    rng = np.random.default_rng(1)
    clock = Clock(0.2, 0.0, 0.0002)
    dev = ideal_device(sim.truth, clock.sample_times(200.0, sim.trial.duration_s)[1], [1.0, 0, 0, 0], [1.0, 0, 0, 0], clock,
                       np.radians(0.2), rng)
    calls = []
    al = align_ga_dtw(ref, dev, GaDtwSettings(population=40, generations=5, max_rate_hz=40.0),
                      progress=lambda done, total: calls.append((done, total))).alignment
    rate = 1.0 / float(np.median(np.diff(ref.t_s)))
    assert al.diagnostics["reference_stride"] == int(np.ceil(rate / 40.0 - 1e-9)) > 1
    assert al.diagnostics["fitness_rate_hz"] <= 40.0 + 1e-6
    assert calls == [(k, 6) for k in range(1, 7)]


def test_the_warp_path_is_on_the_recordings_own_times():
    """The fit runs on times less a whole second near each clock's start; its warp path comes back on the
    recording's own times (a device clock starting at 1.7 s: the path once came back 1 s early, and the
    paper-style score along it was 36-80 deg on such seeds)."""
    from imubench.pipeline.evaluation import AlignOptions, Session, evaluate

    sim = simulate(load_trial("B"), 3)
    ref = to_attitude(sim.vicon)
    ref = ref.subset(ref.t_s < 12)
    clock = Clock(1.7, 0.0, 0.0002)
    dev = ideal_device(sim.truth, clock.sample_times(100.0, sim.trial.duration_s)[1], [1.0, 0, 0, 0], [1.0, 0, 0, 0], clock,
                       np.radians(0.2), np.random.default_rng(1))
    assert dev.t_s[0] > 1.0
    options = AlignOptions(settings=GaDtwSettings(population=40, generations=5, max_rate_hz=40.0))
    result = evaluate(Session(ref, {"dev": dev}, None), method="ga-dtw", options=options).devices["dev"]
    al, path = result.alignment, result.details
    assert dev.t_s[0] - 0.05 <= path.path_t_dev_s.min() and path.path_t_dev_s.max() <= dev.t_s[-1] + 0.05
    on_line = al.offset_s + (1.0 + al.drift_ppm * 1e-6) * path.path_t_dev_s
    assert np.median(np.abs(path.path_t_ref_s - on_line)) < 0.4  # the warp follows the fitted clock line (1 s off before)
