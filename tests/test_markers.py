import numpy as np
import pytest
from conftest import random_quats
from scipy.spatial.transform import Rotation

from imubench.core import markers, wahba
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import MarkerSeries

# an L-frame: V0 corner, V3 on the x arm, V2 on the y arm, V1 off the arms (metres)
LAYOUT = {"V0": [0.0, 0.0, 0.0], "V1": [0.12, 0.09, 0.0], "V2": [0.0, 0.25, 0.0], "V3": [0.35, 0.0, 0.0]}


def synth(rng, n=400, noise_m=0.0):
    q = random_quats(rng, n)
    pos0 = rng.uniform(-1, 1, (n, 3)) + [0, 0, 1.2]
    body = np.array(list(LAYOUT.values()))
    pts = pos0[:, None, :] + rot.rotate(q[:, None, :], body[None, :, :]) + rng.normal(0, noise_m, (n, 4, 3))
    return MarkerSeries(np.arange(n) / 100.0, pts, tuple(LAYOUT), frame="vicon_world"), q


@pytest.mark.parametrize("method", ["three", "fit"])
def test_noiseless_markers_give_the_body_attitude(rng, method):
    m, q = synth(rng)
    fn = markers.three_marker_attitude if method == "three" else markers.fit_attitude
    att = fn(m, child="lframe")
    assert (att.parent, att.child) == ("vicon_world", "lframe")
    assert np.degrees(rot.angle_between(att.q_wxyz, q)).max() < 1e-9


def test_layout_is_measured_in_the_lframe(rng):
    m, _ = synth(rng, noise_m=1e-4)
    est = markers.estimate_layout(m)
    for name, p in LAYOUT.items():
        np.testing.assert_allclose(est[name], p, atol=5e-5)


def test_too_few_markers_make_gaps_not_attitudes(rng):
    m, q = synth(rng, n=50)
    pos = np.array(m.positions_m)
    pos[10, 3] = np.nan  # V3 hidden: the three-marker method cannot work, the fit can (V0, V1, V2)
    pos[20, 1:] = np.nan  # only V0 seen: nothing can
    pos[30, [1, 3]] = np.nan  # V0 and V2 seen only
    m2 = MarkerSeries(m.t_s, pos, m.names)
    three = markers.three_marker_attitude(m2)
    np.testing.assert_allclose(three.gap_t_s, m.t_s[[10, 20, 30]])
    fit = markers.fit_attitude(m2, LAYOUT)
    np.testing.assert_allclose(fit.gap_t_s, m.t_s[[20, 30]])
    keep = np.isin(m.t_s, fit.t_s)
    assert np.degrees(rot.angle_between(fit.q_wxyz, q[keep])).max() < 1e-9


def test_collinear_markers_are_a_gap():
    layout = {"A": [0, 0, 0], "B": [0.1, 0, 0], "C": [0.2, 0, 0], "D": [0, 0.1, 0]}
    pts = np.array([list(layout.values())] * 3, dtype=float) + [0, 0, 1.0]
    pts[1, 3] = np.nan  # A, B, C in a line
    m = MarkerSeries(np.arange(3) * 0.01, pts, tuple(layout))
    att = markers.fit_attitude(m, layout)
    np.testing.assert_allclose(att.gap_t_s, [0.01])


def test_kabsch_matches_scipy_align_vectors(rng):
    body = np.array(list(LAYOUT.values()))
    pts = rng.normal(0, 0.3, (20, 4, 3))  # not a rigid copy: a genuine least-squares problem
    w = rng.uniform(0.5, 2.0, (20, 4))
    r, t = wahba.kabsch(body, pts, w)
    for k in range(20):
        a = pts[k] - np.average(pts[k], axis=0, weights=w[k])
        b = body - np.average(body, axis=0, weights=w[k])
        ref, _ = Rotation.align_vectors(a, b, weights=w[k])
        np.testing.assert_allclose(r[k], ref.as_matrix(), atol=1e-9)
    assert np.allclose(np.linalg.det(r), 1.0)


def test_no_visible_frame_is_an_error(rng):
    m, _ = synth(rng, n=5)
    pos = np.full_like(m.positions_m, np.nan)
    with pytest.raises(ImubenchError, match="no frame"):
        markers.three_marker_attitude(MarkerSeries(m.t_s, pos, m.names, source="v.csv"))


def test_the_fit_in_blocks_of_frames_is_the_fit_of_all_at_once(monkeypatch):
    from imubench.core import markers as mk
    from imubench.core import threads
    from imubench.sim import load_trial, parse_overrides, simulate

    sim = simulate(load_trial("B", parse_overrides(["duration_s=20.0", "vicon.occlusion_rate_hz=0.5", "vicon.occlusion_mean_s=0.3"])), 3)
    whole = mk.fit_attitude(sim.vicon)
    layout = mk.estimate_layout(sim.vicon)
    monkeypatch.setattr(mk, "FIT_BLOCK", 77)
    for cores in (1, 2, 3):  # the blocks fitted one after the other, and shared by threads
        monkeypatch.setattr(threads.os, "cpu_count", lambda: cores)
        blocks = mk.fit_attitude(sim.vicon)
        np.testing.assert_array_equal(blocks.t_s, whole.t_s)
        np.testing.assert_array_equal(blocks.q_wxyz, whole.q_wxyz)
        np.testing.assert_array_equal(blocks.gap_t_s, whole.gap_t_s)
        assert list(blocks.masks) == list(whole.masks) and all(np.array_equal(blocks.masks[k], whole.masks[k]) for k in whole.masks)
        assert all(np.array_equal(v, layout[k]) for k, v in mk.estimate_layout(sim.vicon).items())
    assert len(whole.gap_t_s) > 0  # occluded frames were in the blocks
