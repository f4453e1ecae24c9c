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


def _noisy_take(rng, n=300, noise_m=2e-4):
    """Four markers on a moving L-frame with measurement noise: every fourth difference is noise-sized."""
    t = np.arange(n) / 100.0
    q = rot.from_rotvec(np.column_stack([np.sin(t), 0.5 * np.cos(0.7 * t), 0.3 * t]))
    body = np.array(list(LAYOUT.values()))
    pts = np.array([0.1, 0.2, 1.0]) + rot.rotate(q[:, None, :], body[None]) + rng.normal(0, noise_m, (n, 4, 3))
    return t, pts


def test_a_spline_filled_span_is_found_frame_for_frame_and_noise_is_not(rng):
    """Frames 100-139 replaced by the cubic through frames 95, 99, 140 and 144 (a mocap system's fill: frames 99-140 lie
    on it): the frames inside, 100-139, are flagged and nothing else; a quiet run shorter than FILL_MIN_FRAMES is not."""
    t, pts = _noisy_take(rng)
    assert not markers.filled_frames(pts).any()
    filled = pts.copy()
    span = np.arange(100, 140)
    for m in range(4):
        for k in range(3):
            c = np.polyfit(t[[95, 99, 140, 144]], pts[[95, 99, 140, 144], m, k], 3)
            filled[span, m, k] = np.polyval(c, t[span])
    found = markers.filled_frames(filled)
    # the fourth differences 99..136 span frames 99..140 alone: their quiet run's inner frames are 100..139
    assert np.flatnonzero(found).tolist() == list(range(100, 140))
    hidden = filled.copy()
    hidden[:, 1] = np.nan  # a marker never seen does not hide the fill of the others
    assert np.flatnonzero(markers.filled_frames(hidden)).tolist() == list(range(100, 140))
    short = pts.copy()
    short_span = np.arange(100, 100 + markers.FILL_MIN_FRAMES + 2)  # frames 99..109 on a cubic: FILL_MIN_FRAMES - 1 quiet differences
    for m in range(4):
        for k in range(3):
            short[short_span, m, k] = np.polyval(np.polyfit(t[[95, 99, 115, 119]], pts[[95, 99, 115, 119], m, k], 3), t[short_span])
    assert not markers.filled_frames(short).any()
    just = pts.copy()
    just_span = np.arange(100, 100 + markers.FILL_MIN_FRAMES + 3)  # frames 99..110: FILL_MIN_FRAMES quiet differences, flagged
    for m in range(4):
        for k in range(3):
            just[just_span, m, k] = np.polyval(np.polyfit(t[[95, 99, 115, 119]], pts[[95, 99, 115, 119], m, k], 3), t[just_span])
    assert np.flatnonzero(markers.filled_frames(just)).tolist() == list(range(100, 100 + markers.FILL_MIN_FRAMES + 2))
    assert not markers.filled_frames(pts[: markers.FILL_MIN_FRAMES + 3]).any()  # too short a take to say
    assert not markers.filled_frames(np.full((50, 4, 3), np.nan)).any()
    assert not markers.filled_frames(np.zeros((50, 4, 3))).any()  # markers that never move: no noise to compare with


def test_the_filled_and_misfit_frames_reach_the_attitude_as_masks(rng):
    t, pts = _noisy_take(rng)
    span = np.arange(100, 140)
    for m in range(4):
        for k in range(3):
            pts[span, m, k] = np.polyval(np.polyfit(t[[95, 99, 140, 144]], pts[[95, 99, 140, 144], m, k], 3), t[span])
    pts[200, [1, 2]] = pts[200, [2, 1]]  # two markers swapped in one frame
    m = MarkerSeries(t, pts, tuple(LAYOUT), frame="vicon_world", source="take.csv", clock="vicon")
    att = markers.fit_attitude(m, LAYOUT)
    assert np.flatnonzero(att.masks[markers.FILLED_MASK]).tolist() == list(range(100, 140))
    assert np.flatnonzero(att.masks[markers.MISFIT_MASK]).tolist() == [200]
    assert (att.source, att.clock, att.parent) == ("take.csv", "vicon", "vicon_world")
    np.testing.assert_allclose(att.positions_m, pts.mean(axis=1), atol=1e-12)  # the markers' centroid per frame
    clean = markers.fit_attitude(MarkerSeries(*_noisy_take(rng), tuple(LAYOUT)), LAYOUT)
    assert set(clean.masks) == set()  # a mask that holds nothing is not carried


def test_fit_attitude_refuses_what_it_cannot_fit_and_counts_markers_as_asked(rng):
    m, q = synth(rng, n=30)
    with pytest.raises(ImubenchError, match="at least 3 markers, min_markers=2"):
        markers.fit_attitude(m, LAYOUT, min_markers=2)
    with pytest.raises(ImubenchError, match="3 coordinates, got shape"):
        markers.fit_attitude(m, {"V0": [0.0, 0.0], "V1": [0.1, 0.0], "V2": [0.0, 0.1]})
    pos = np.array(m.positions_m)
    pos[5, 3] = np.nan  # three seen
    m3 = MarkerSeries(m.t_s, pos, m.names)
    assert 0.05 in markers.fit_attitude(m3, LAYOUT).t_s
    assert markers.fit_attitude(m3, LAYOUT, min_markers=4).gap_t_s.tolist() == [0.05]
    sub = {k: LAYOUT[k] for k in ("V0", "V2", "V3")}  # a layout naming three of the four: the fourth is ignored
    np.testing.assert_allclose(np.degrees(rot.angle_between(markers.fit_attitude(m, sub).q_wxyz, q)), 0.0, atol=1e-9)


@pytest.mark.parametrize("method", ["fit", "three"])
def test_to_attitude_takes_the_method_and_the_names_it_is_given(rng, method):
    m, q = synth(rng, n=40)
    renamed = MarkerSeries(m.t_s, m.positions_m, ("O", "B", "Y", "X"), frame=m.frame)  # V0, V1, V2, V3 renamed
    att = markers.to_attitude(renamed, method=method, names=("O", "X", "Y"))
    assert np.degrees(rot.angle_between(att.q_wxyz, q)).max() < 1e-9
    with pytest.raises(ImubenchError, match=r"expected three marker names ORIGIN,X_ARM,Y_ARM, got \['O', 'X'\]"):
        markers.to_attitude(renamed, method=method, names=("O", "X"))
    with pytest.raises(ImubenchError, match=r"unknown marker method 'svd': expected one of \['fit', 'three'\]"):
        markers.to_attitude(renamed, method="svd", names=("O", "X", "Y"))


def test_the_three_marker_frame_is_the_papers_and_undefined_where_the_arms_are_not(rng):
    """x along the x arm, z normal to both arms (x cross y-arm), y = z cross x: a right-handed orthonormal frame;
    identity with a false mask where a marker is missing, two coincide or the arms are parallel."""
    o = rng.normal(size=(6, 3))
    xa = o + rng.normal(size=(6, 3))
    ya = o + rng.normal(size=(6, 3))
    xa[1] = np.nan
    ya[2] = o[2] + 1e-4  # coincides with the origin
    ya[3] = o[3] + 2.0 * (xa[3] - o[3])  # the arms parallel
    ya[4] = o[4] + (xa[4] - o[4]) + np.array([1e-5, 0, 0])  # parallel within 1e-3 of a radian
    r, ok = markers.lframe_matrix(o, xa, ya)
    assert ok.tolist() == [True, False, False, False, False, True]
    np.testing.assert_array_equal(r[~ok], np.tile(np.eye(3), (4, 1, 1)))
    for k in np.flatnonzero(ok):
        x = (xa[k] - o[k]) / np.linalg.norm(xa[k] - o[k])
        z = np.cross(x, ya[k] - o[k])
        z /= np.linalg.norm(z)
        np.testing.assert_allclose(r[k], np.column_stack([x, np.cross(z, x), z]), atol=1e-12)
        np.testing.assert_allclose(r[k].T @ r[k], np.eye(3), atol=1e-12)
        assert np.linalg.det(r[k]) == pytest.approx(1.0)
