import numpy as np
import pytest

from imubench.core import markers
from imubench.core import rotations as rot
from imubench.core.series import MarkerSeries
from imubench.sim.playback import MARKERS, load_model, playback

G = np.array([0.0, 0.0, -9.81])


def roll_motion(t, amp=1.2, f=0.7):
    w = 2 * np.pi * f
    zero = np.zeros_like(t)
    qpos = np.column_stack([zero, zero, amp * np.sin(w * t)])
    qvel = np.column_stack([zero, zero, amp * w * np.cos(w * t)])
    qacc = np.column_stack([zero, zero, -amp * w**2 * np.sin(w * t)])
    return qpos, qvel, qacc


def test_accelerometer_and_gyro_match_the_analytic_rigid_body():
    t = np.arange(0, 3, 0.001)
    qpos, qvel, qacc = roll_motion(t)
    truth = playback(t, qpos, qvel, qacc, magnetic_uT=[5.0, 20.0, -40.0])
    m = load_model()
    r_b = np.array(m.body("wb3").pos + m.site("wb3").pos)  # site position in L-frame coordinates (origin = pivot)
    assert np.hypot(r_b[1], r_b[2]) > 0.04  # off the roll axis
    w = np.column_stack([qvel[:, 2], 0 * t, 0 * t])
    a = np.column_stack([qacc[:, 2], 0 * t, 0 * t])
    q = rot.from_euler_zyx(qpos)
    g_b = rot.rotate(rot.conjugate(q), np.tile(G, (len(t), 1)))
    tangential = np.cross(a, r_b)
    centripetal = np.cross(w, np.cross(w, r_b))  # = -w^2 r_perp, towards the axis
    expected = tangential + centripetal - g_b
    s = truth.sites["wb3"]
    np.testing.assert_allclose(s.acc_m_s2, expected, atol=1e-9)
    assert np.abs(centripetal).max() > 1.0 and np.abs(tangential).max() > 1.0  # both terms matter here
    np.testing.assert_allclose(s.gyr_rad_s, w, atol=1e-12)
    np.testing.assert_allclose(s.mag_uT, rot.rotate(rot.conjugate(q), np.tile([5.0, 20.0, -40.0], (len(t), 1))), atol=1e-9)
    assert np.degrees(rot.angle_between(truth.q_world_lframe, q)).max() < 1e-9


def free_motion(t):
    f = np.array([[0.13, 0.31, 0.57], [0.21, 0.43, 0.11], [0.17, 0.29, 0.61]])  # yaw, pitch, roll tones
    amp = np.array([[1.5, 0.4, 0.2], [0.5, 0.3, 0.1], [1.0, 0.5, 0.3]])
    ph = 2 * np.pi * f[None] * t[:, None, None]
    om = 2 * np.pi * f[None]
    qpos = (amp * np.sin(ph)).sum(axis=2)
    qvel = (amp * om * np.cos(ph)).sum(axis=2)
    qacc = (-amp * om**2 * np.sin(ph)).sum(axis=2)
    return qpos, qvel, qacc


def test_free_rotation_gyro_is_the_body_rate_of_the_orientation():
    t = np.arange(0, 10, 0.001)
    truth = playback(t, *free_motion(t))
    s = truth.sites["ic3"]
    w_num = rot.angular_rate(t, s.q_world_site)
    np.testing.assert_allclose(s.gyr_rad_s[1:-1], w_num[1:-1], atol=1e-4)


def test_noiseless_markers_give_the_lframe_attitude():
    t = np.arange(0, 10, 0.01)
    truth = playback(t, *free_motion(t))
    pos = np.stack([truth.markers_m[k] for k in MARKERS], axis=1)
    m = MarkerSeries(t, pos, MARKERS, frame="vicon_world")
    for att in (markers.three_marker_attitude(m), markers.fit_attitude(m)):
        assert np.degrees(rot.angle_between(att.q_wxyz, truth.q_world_lframe)).max() < 0.01


def test_playback_is_bit_reproducible():
    t = np.arange(0, 1, 0.001)
    a = playback(t, *free_motion(t))
    b = playback(t, *free_motion(t))
    np.testing.assert_array_equal(a.sites["wb3"].acc_m_s2, b.sites["wb3"].acc_m_s2)


def test_bad_motion_is_an_error():
    from imubench.core.errors import ImubenchError

    t = np.arange(0, 1, 0.01)
    qpos, qvel, qacc = roll_motion(t)
    with pytest.raises(ImubenchError, match="qvel"):
        playback(t, qpos, qvel[:, :2], qacc)
    with pytest.raises(ImubenchError, match="no model"):
        load_model("nosuch")


def test_model_elements_are_named_and_sized_as_the_paper():
    import mujoco

    m = load_model()
    for objtype, count in ((mujoco.mjtObj.mjOBJ_BODY, m.nbody), (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
                           (mujoco.mjtObj.mjOBJ_SITE, m.nsite), (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
                           (mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor)):
        names = [mujoco.mj_id2name(m, objtype, i) for i in range(1 if objtype == mujoco.mjtObj.mjOBJ_BODY else 0, count)]
        assert all(names) and len(set(names)) == len(names)
    full_mm = {name: sorted(2000 * m.geom(f"{name}_housing").size) for name in ("wb3", "ic3")}
    np.testing.assert_allclose(full_mm["wb3"], sorted([27, 23, 11]), atol=1e-9)
    np.testing.assert_allclose(full_mm["ic3"], sorted([26.2, 39.2, 14.8]), atol=1e-9)
    for name in ("wb3", "ic3", *MARKERS):
        site = m.site(name)
        pos = site.pos + (m.body(name).pos if name in ("wb3", "ic3") else 0)
        assert min(np.hypot(pos[1], pos[2]), np.hypot(pos[0], pos[2]), np.hypot(pos[0], pos[1])) > 0.04, name  # off every axis
    assert m.body("wb3").parentid[0] == m.body("lframe").id and m.body("ic3").parentid[0] == m.body("lframe").id
    np.testing.assert_allclose(m.site("pivot").pos, m.body("lframe").pos)
