import numpy as np
import pytest
from conftest import random_quats
from scipy.spatial.transform import Rotation

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError

N = 10_000


def same_rotation(q1, q2, atol=1e-9):
    return np.all(np.abs(np.abs(np.einsum("ij,ij->i", q1, q2)) - 1.0) < atol)


def test_multiply_matches_scipy(rng):
    a, b = random_quats(rng, N), random_quats(rng, N)
    ref = (Rotation.from_quat(a, scalar_first=True) * Rotation.from_quat(b, scalar_first=True)).as_quat(scalar_first=True)
    assert same_rotation(rot.multiply(a, b), ref)


def test_frame_chaining_convention(rng):
    # q_ac = q_ab * q_bc: rotating c-coordinates into a in two steps equals one step
    q_ab, q_bc = random_quats(rng, N), random_quats(rng, N)
    v_c = rng.normal(size=(N, 3))
    two_steps = rot.rotate(q_ab, rot.rotate(q_bc, v_c))
    np.testing.assert_allclose(rot.rotate(rot.multiply(q_ab, q_bc), v_c), two_steps, atol=1e-12)
    np.testing.assert_allclose(rot.rotate(q_ab, v_c), Rotation.from_quat(q_ab, scalar_first=True).apply(v_c), atol=1e-12)


def test_conjugate_is_inverse(rng):
    q = random_quats(rng, N)
    prod = rot.multiply(q, rot.conjugate(q))
    np.testing.assert_allclose(np.abs(prod[:, 0]), 1.0, atol=1e-12)


def test_matrix_round_trip_and_scipy(rng):
    q = random_quats(rng, N)
    m = rot.to_matrix(q)
    np.testing.assert_allclose(m, Rotation.from_quat(q, scalar_first=True).as_matrix(), atol=1e-12)
    back = rot.from_matrix(m)
    assert same_rotation(back, q)
    assert (back[:, 0] >= 0).all()


def test_matrix_conversion_at_180_degrees():
    # the paper's eq. 3 divides by 4 q0 = 0 here
    axes = np.eye(3)
    q = rot.from_matrix(Rotation.from_rotvec(np.pi * axes).as_matrix())
    np.testing.assert_allclose(np.abs(q[:, 1:]), axes, atol=1e-12)
    np.testing.assert_allclose(q[:, 0], 0.0, atol=1e-12)


def test_euler_matches_scipy_and_round_trips(rng):
    q = random_quats(rng, N)
    ypr = rot.to_euler_zyx(q)
    np.testing.assert_allclose(ypr, Rotation.from_quat(q, scalar_first=True).as_euler("ZYX"), atol=1e-10)
    away = np.abs(ypr[:, 1]) < np.radians(89.0)
    back = rot.to_euler_zyx(rot.from_euler_zyx(ypr[away]))
    np.testing.assert_allclose(back, ypr[away], atol=1e-9)
    assert same_rotation(rot.from_euler_zyx(ypr), q)


def test_euler_is_intrinsic_zyx_yaw_pitch_roll():
    yaw, pitch, roll = 0.3, -0.2, 0.7
    q = rot.from_euler_zyx([yaw, pitch, roll])
    rz = Rotation.from_rotvec([0, 0, yaw])
    ry = Rotation.from_rotvec([0, pitch, 0])
    rx = Rotation.from_rotvec([roll, 0, 0])
    np.testing.assert_allclose(rot.to_matrix(q), (rz * ry * rx).as_matrix(), atol=1e-12)
    # the paper's eq. 13 (phi = roll, theta = pitch, psi = yaw)
    c, s = np.cos, np.sin
    r2, p2, y2 = roll / 2, pitch / 2, yaw / 2
    eq13 = [
        c(r2) * c(p2) * c(y2) + s(r2) * s(p2) * s(y2),
        s(r2) * c(p2) * c(y2) - c(r2) * s(p2) * s(y2),
        c(r2) * s(p2) * c(y2) + s(r2) * c(p2) * s(y2),
        c(r2) * c(p2) * s(y2) - s(r2) * s(p2) * c(y2),
    ]
    np.testing.assert_allclose(q, eq13, atol=1e-12)


@pytest.mark.parametrize("pitch_deg", [90.0, -90.0])
def test_euler_at_gimbal_lock_is_documented(pitch_deg, rng):
    ypr = np.column_stack([rng.uniform(-170, 170, 50), np.full(50, pitch_deg), rng.uniform(-170, 170, 50)])
    q = rot.from_euler_zyx(ypr, degrees=True)
    out = rot.to_euler_zyx(q, degrees=True)
    np.testing.assert_allclose(out[:, 1], pitch_deg, atol=1e-6)
    np.testing.assert_allclose(out[:, 2], 0.0, atol=1e-6)  # roll folded into yaw
    assert same_rotation(rot.from_euler_zyx(out, degrees=True), q, atol=1e-9)  # same rotation


def test_continuity_removes_sign_flips(rng):
    t = np.linspace(0, 10, 2000)
    q = rot.from_rotvec(np.column_stack([np.sin(t), 2 * t, 0.5 * t]))
    flipped = q * rng.choice([-1.0, 1.0], size=(len(q), 1))
    fixed = rot.continuous(flipped)
    assert (np.einsum("ij,ij->i", fixed[1:], fixed[:-1]) > 0).all()
    assert same_rotation(fixed, q)
    np.testing.assert_array_equal(fixed[0], flipped[0])


def test_angle_small_and_large():
    th = np.array([1e-9, 1e-4, 1.0, np.pi - 1e-6, np.pi])
    q = rot.from_rotvec(th[:, None] * [0, 1, 0])
    np.testing.assert_allclose(rot.angle(q), th, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(rot.angle(-q), th, rtol=1e-9, atol=1e-15)


def test_rotvec_round_trip(rng):
    q = random_quats(rng, N)
    assert same_rotation(rot.from_rotvec(rot.to_rotvec(q)), q)


def test_normalized_rejects_zero_and_nan():
    with pytest.raises(ImubenchError, match="sample 1"):
        rot.normalized(np.array([[1.0, 0, 0, 0], [0.0, 0, 0, 0]]))
    with pytest.raises(ImubenchError, match="unit quaternion"):
        rot.normalized(np.array([[np.nan, 0, 0, 0]]))
    np.testing.assert_allclose(rot.normalized([[1.001, 0, 0, 0]]), [[1.0, 0, 0, 0]])


def test_angular_rate_constant_rotation_irregular_time(rng):
    w_child = np.array([0.4, -1.1, 2.5])  # rad/s in the body frame
    q0 = random_quats(rng, 1)[0]
    t = np.cumsum(rng.uniform(0.004, 0.02, 500))
    q = rot.multiply(q0, rot.from_rotvec(t[:, None] * w_child))
    np.testing.assert_allclose(rot.angular_rate(t, q), np.tile(w_child, (len(t), 1)), atol=1e-9)
    w_parent = rot.angular_rate(t, q, frame="parent")
    np.testing.assert_allclose(w_parent, np.tile(rot.rotate(q0, w_child), (len(t), 1)), atol=1e-9)


def test_angular_rate_has_no_half_sample_delay():
    # sinusoidal rate about z: a backward difference would lag by half a sample
    fs = 100.0
    t = np.arange(0, 2, 1 / fs)
    f = 2.0
    theta = np.sin(2 * np.pi * f * t)
    q = rot.from_rotvec(np.column_stack([0 * t, 0 * t, theta]))
    w = rot.angular_rate(t, q)[1:-1, 2]
    true = 2 * np.pi * f * np.cos(2 * np.pi * f * t[1:-1])
    lag = np.argmax(np.correlate(w, true, "full")) - (len(w) - 1)
    assert lag == 0
    # central difference error is second order: amplitude sinc-shrink only, about (w dt)^2 / 6
    assert np.max(np.abs(w - true)) < 2 * np.pi * f * ((2 * np.pi * f / fs) ** 2 / 6) * 1.05


def test_to_rotvec_equals_scipy_at_every_angle(rng):
    q = random_quats(rng, 2000)
    q[:5] = [[1, 0, 0, 0], [-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 0], [1e-9, 0, 0, 1]]  # identity, both signs, pi
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    ours = rot.to_rotvec(q)
    theirs = Rotation.from_quat(q, scalar_first=True).as_rotvec()
    same = np.abs(ours - theirs).max(axis=1) < 1e-12
    # at exactly pi both +axis and -axis are right
    at_pi = np.abs(np.linalg.norm(theirs, axis=1) - np.pi) < 1e-6
    assert same[~at_pi].all() and np.allclose(np.abs(ours[at_pi]), np.abs(theirs[at_pi]), atol=1e-9)
    small = rot.from_rotvec([[1e-13, -2e-13, 3e-13]])
    np.testing.assert_allclose(rot.to_rotvec(small), [[1e-13, -2e-13, 3e-13]], rtol=1e-6)


def test_from_rotvec_equals_scipy_at_every_angle(rng):
    v = rng.normal(size=(3000, 3)) * np.concatenate([rng.uniform(0, np.pi, 2000), rng.uniform(0, 2e-3, 990), np.zeros(10)])[:, None]
    v[-1] = [np.pi, 0, 0]
    ours = rot.from_rotvec(v)
    theirs = Rotation.from_rotvec(v).as_quat(scalar_first=True)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=2e-15)
    assert rot.from_rotvec([0.1, 0.2, 0.3]).shape == (4,) and rot.from_rotvec(np.zeros((2, 5, 3))).shape == (2, 5, 4)


def test_to_matrix_equals_scipy(rng):
    q = random_quats(rng, 2000) * rng.uniform(0.999, 1.001, (2000, 1))  # nearly unit, as a file gives them
    np.testing.assert_allclose(rot.to_matrix(q), Rotation.from_quat(q, scalar_first=True).as_matrix(), rtol=0, atol=1e-14)
    assert rot.to_matrix([1.0, 0, 0, 0]).shape == (3, 3)


def test_euler_equals_scipy_at_and_near_gimbal_lock(rng):
    import warnings

    ypr = np.column_stack([rng.uniform(-np.pi, np.pi, 600), np.repeat([np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-8, 0.3, -1.2, 1.5707], 100),
                           rng.uniform(-np.pi, np.pi, 600)])
    q = Rotation.from_euler("ZYX", ypr).as_quat(scalar_first=True) * rng.uniform(0.99, 1.01, (600, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = Rotation.from_quat(q, scalar_first=True).as_euler("ZYX", degrees=True)
    np.testing.assert_allclose(rot.to_euler_zyx(q, degrees=True), theirs, rtol=0, atol=1e-9)


def test_from_matrix_equals_scipy(rng):
    q = random_quats(rng, 3000)
    q[:4] = [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [1e-9, 0.6, 0.8, 0]]  # 180 deg turns: w is the smallest
    mats = Rotation.from_quat(q, scalar_first=True).as_matrix()
    mats[-500:] += rng.normal(0, 1e-4, (500, 3, 3))  # not orthonormal: the nearest rotation
    theirs = Rotation.from_matrix(mats).as_quat(scalar_first=True)
    theirs = np.where(theirs[:, :1] < 0, -theirs, theirs)
    np.testing.assert_allclose(rot.from_matrix(mats), theirs, rtol=0, atol=1e-14)
    assert rot.from_matrix(np.eye(3)).shape == (4,)
    with pytest.raises(ImubenchError, match="determinant"):
        rot.from_matrix(np.diag([1.0, 1.0, -1.0]))


def test_rms_angle_between_equals_scipy(rng):
    """The RMS angle between two estimates (score_sigma, the --method none claim check, the fast method's quick residual)
    against scipy's magnitude of the rotation between them, whatever the quaternions' signs."""
    a, b = random_quats(rng, 200), random_quats(rng, 200)
    b[::3] *= -1.0
    magnitude = (Rotation.from_quat(a, scalar_first=True).inv() * Rotation.from_quat(b, scalar_first=True)).magnitude()
    expected = float(np.sqrt(np.mean(magnitude**2)))
    assert rot.rms_angle_between(a, b) == pytest.approx(expected, rel=1e-12)
    assert rot.rms_angle_between(a, b, degrees=True) == pytest.approx(np.degrees(expected), rel=1e-12)


def test_rotvec_between_is_scipys_smallest_rotation(rng):
    """The smallest rotation taking a onto b (the rig check's tilt, the field's heading about a measured vertical) equals
    scipy's align_vectors for one vector pair (the minimal rotation); parallel vectors give none."""
    a, b = rng.normal(size=(2, 20, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    for u, v in zip(a, b):
        expected = Rotation.align_vectors(v[None], u[None])[0].as_rotvec()
        np.testing.assert_allclose(rot.rotvec_between(u, v), expected, atol=1e-9)
    np.testing.assert_array_equal(rot.rotvec_between(a[0], a[0]), np.zeros(3))


@pytest.mark.parametrize("n", [1, 3, 500])
def test_random_rotations_are_scipys_draws_and_leave_the_generator_where_scipy_does(n):
    """rot.random draws what scipy's Rotation.random draws from the same generator (the simulator's mountings and GA+DTW's
    first population keep their seeds' values), scalar-first, and leaves the generator in the same state. Held to an
    ulp or two, not to the bit: the normalising sum may be ordered otherwise on another CPU."""
    for seed in range(20):
        ours, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        q = rot.random(n, ours)
        expected = Rotation.random(n, random_state=theirs).as_quat(scalar_first=True)
        np.testing.assert_allclose(q, expected, rtol=0, atol=5e-16)
        assert ours.random() == theirs.random()
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)


@pytest.mark.parametrize("degrees", [False, True])
def test_euler_angles_to_quaternions_are_scipys_to_an_ulp_sign_included(degrees):
    """from_euler_zyx multiplies qz(yaw) qy(pitch) qx(roll) out as scipy's from_euler("ZYX") does: the same quaternion
    (not only the same rotation: the sign too) for any angles, one triple or many, gimbal lock included."""
    rng = np.random.default_rng(5)
    ypr = np.column_stack([rng.uniform(-np.pi, np.pi, 2000), rng.uniform(-np.pi / 2, np.pi / 2, 2000), rng.uniform(-np.pi, np.pi, 2000)])
    ypr = np.vstack([ypr, [[0.0, np.pi / 2, 0.0], [np.pi, 0.0, np.pi], [-np.pi, -np.pi / 2, np.pi], [0.0, 0.0, 0.0]]])
    if degrees:
        ypr = np.degrees(ypr)
    expected = Rotation.from_euler("ZYX", ypr, degrees=degrees).as_quat(scalar_first=True)
    np.testing.assert_allclose(rot.from_euler_zyx(ypr, degrees=degrees), expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(rot.from_euler_zyx(ypr[7], degrees=degrees), expected[7], rtol=0, atol=1e-15)
    assert rot.from_euler_zyx(ypr[7], degrees=degrees).shape == (4,)
    with pytest.raises(ImubenchError, match="yaw, pitch, roll"):
        rot.from_euler_zyx([0.1, 0.2])


def test_continuous_flips_each_sample_to_its_predecessors_hemisphere_and_keeps_the_first():
    rng = np.random.default_rng(11)
    q = rot.from_rotvec(np.cumsum(rng.normal(0, 0.2, (200, 3)), axis=0))
    signs = rng.choice([-1.0, 1.0], 200)
    flipped = q * signs[:, None]
    out = rot.continuous(flipped)
    assert (np.einsum("ij,ij->i", out[1:], out[:-1]) >= 0).all()
    np.testing.assert_array_equal(out[0], flipped[0])
    np.testing.assert_array_equal(np.abs(out), np.abs(flipped))  # only signs change
    np.testing.assert_array_equal(out, q * signs[0])  # the whole series on the first sample's side
    copy = flipped.copy()
    assert rot.continuous(copy) is not copy and (copy == flipped).all()  # a new array by default
    same = rot.continuous(copy, in_place=True)
    assert same is copy and (copy == out).all()
    one = flipped[:1].copy()
    assert rot.continuous(one) is not one and rot.continuous(one, in_place=True) is one
    assert rot.continuous(flipped[0]).shape == (4,)
    orthogonal = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])  # dot 0: kept as is
    np.testing.assert_array_equal(rot.continuous(orthogonal), orthogonal)


def test_mean_rotation_is_scipys_whatever_the_signs():
    rng = np.random.default_rng(12)
    q = rot.from_rotvec(rng.normal(0, 0.2, (50, 3)) + [0.3, -1.0, 0.5]) * rng.choice([-1.0, 1.0], 50)[:, None]
    m = rot.mean_rotation(q)
    expected = Rotation.from_quat(q, scalar_first=True).mean().as_quat(scalar_first=True)
    assert rot.angle_between(m[None], expected[None])[0] < 1e-9 and np.linalg.norm(m) == pytest.approx(1.0)


@pytest.mark.parametrize("frame", ["child", "parent"])
def test_angular_rate_is_the_central_difference_with_one_sided_ends(frame):
    rng = np.random.default_rng(13)
    t = np.cumsum(rng.uniform(0.005, 0.02, 60))
    q = rot.from_rotvec(np.cumsum(rng.normal(0, 0.05, (60, 3)), axis=0)) * rng.choice([-1.0, 1.0], 60)[:, None]
    w = rot.angular_rate(t, q, frame=frame)
    qc = rot.continuous(q)
    for k in range(60):
        lo, hi = (0, 1) if k == 0 else (58, 59) if k == 59 else (k - 1, k + 1)
        delta = rot.multiply(rot.conjugate(qc[lo]), qc[hi])
        expected = rot.to_rotvec(delta) / (t[hi] - t[lo])
        if frame == "parent":  # the same rate in the parent frame: turned by the attitude at the sample
            expected = rot.rotate(qc[k], expected)
        np.testing.assert_allclose(w[k], expected, rtol=1e-9, atol=1e-12)
    with pytest.raises(ImubenchError, match="frame must be 'child' or 'parent', got 'world'"):
        rot.angular_rate(t, q, frame="world")
    with pytest.raises(ImubenchError, match="at least 2 samples with one timestamp each, got 60 and 59"):
        rot.angular_rate(t, q[:59])
    with pytest.raises(ImubenchError, match="got 1 and 1"):
        rot.angular_rate(t[:1], q[:1])


@pytest.mark.parametrize("n", [1, 8192, 8193, 20000])
def test_long_series_in_blocks_give_what_one_call_gives(n):
    """multiply, and every function applied a block of rows at a time (_in_blocks: to_rotvec, to_matrix, ...), give
    scipy's values on series shorter, as long as and longer than a block, with one side broadcast; a conjugate is a copy."""
    rng = np.random.default_rng(n)
    a, b = Rotation.random(n, random_state=rng), Rotation.random(n, random_state=rng)
    qa, qb = a.as_quat(scalar_first=True), b.as_quat(scalar_first=True)
    expected = (a * b).as_quat(scalar_first=True)
    got = rot.multiply(qa, qb)
    assert got.shape == (n, 4)
    np.testing.assert_allclose(got * np.sign(np.sum(got * expected, axis=1))[:, None], expected, atol=1e-14)
    one = rot.multiply(qa[0], qb)  # one quaternion against the series
    np.testing.assert_allclose(np.abs(np.sum(one * (a[0] * b).as_quat(scalar_first=True), axis=1)), 1.0, atol=1e-12)
    other = rot.multiply(qa, qb[0])
    np.testing.assert_allclose(np.abs(np.sum(other * (a * b[0]).as_quat(scalar_first=True), axis=1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(rot.to_rotvec(qa), a.as_rotvec() * np.sign(qa[:, :1]) * np.sign(a.as_quat(scalar_first=True)[:, :1]),
                               atol=1e-12)
    np.testing.assert_allclose(rot.to_matrix(qa), a.as_matrix(), atol=1e-12)
    c = rot.conjugate(qa)
    assert c is not qa and (qa[:, 1:] == -c[:, 1:]).all() and (qa[:, 0] == c[:, 0]).all()


def test_as_rotation_and_from_rotation_are_the_bridge_to_scipy_scalar_first():
    rng = np.random.default_rng(14)
    q = rot.random(20, rng)
    r = rot.as_rotation(q)
    np.testing.assert_allclose(r.as_quat(scalar_first=True) * np.sign(r.as_quat(scalar_first=True)[:, :1]) * np.sign(q[:, :1]), q, atol=1e-15)
    np.testing.assert_allclose(r.as_matrix(), rot.to_matrix(q), atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(rot.from_rotation(r) * q, axis=1)), 1.0, atol=1e-15)
    assert rot.as_rotation(q[0]).single
