"""The small core modules each against an independent statement of what they compute: earth frames against their
axis definitions, Wahba's solutions against scipy's, the masked correlation against a loop over lags, body rates
against a constant rotation, the t half-width against scipy.stats, the declared latency's parsing, the registry's
lookups and the project error's one-line text."""

import math

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation

from imubench.core import earth, wahba
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.intervals import t_half_width
from imubench.core.latency import SensorLatency, parse_latency
from imubench.core.rates import analysis_grid, body_rates, masked_ncc
from imubench.core.registry import Registry
from imubench.core.series import AttitudeSeries

# --- earth frames ----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("convention", earth.CONVENTIONS)
def test_an_earth_frame_puts_its_axes_where_its_name_says(convention):
    """North 30 deg from the world's +x: each convention's x, y, z land on its named directions in the world."""
    heading = math.radians(30.0)
    q = earth.q_world_earth(convention, heading)
    north = np.array([math.cos(heading), math.sin(heading), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    east = np.cross(north, up)
    named = {"enu": (east, north, up), "ned": (north, east, -up), "nwu": (north, -east, up)}[convention]
    for axis, expected in zip(np.eye(3), named):
        np.testing.assert_allclose(rot.rotate(q, axis), expected, atol=1e-12)
    np.testing.assert_allclose(earth.up_in(convention), rot.rotate(rot.conjugate(q), up), atol=1e-12)
    assert earth.convention_of(f"vicon_{convention.upper()}") == convention and earth.convention_of(convention) == convention


def test_an_earth_frame_from_directions_takes_north_horizontal_and_up_as_given():
    """A dipping field and a tilted up: north is the field's part perpendicular to up, whatever its length."""
    up = np.array([0.0, math.sin(0.02), math.cos(0.02)])
    field = 40.0 * np.array([0.3, 0.9, -0.8])
    q = earth.q_world_earth_from("enu", field, 3.0 * up)
    horizontal = field - (field @ up) * up
    np.testing.assert_allclose(rot.rotate(q, [0.0, 0.0, 1.0]), up, atol=1e-12)
    np.testing.assert_allclose(rot.rotate(q, [0.0, 1.0, 0.0]), horizontal / np.linalg.norm(horizontal), atol=1e-12)
    with pytest.raises(ImubenchError, match="vertical"):
        earth.q_world_earth_from("enu", [0.0, 0.0, -5.0], [0.0, 0.0, 1.0])
    with pytest.raises(ImubenchError, match="unknown earth frame convention 'xyz'"):
        earth.q_world_earth_from("xyz", field, up)
    with pytest.raises(ImubenchError, match="unknown earth frame convention"):
        earth.up_in("enu_")
    assert earth.convention_of("vicon_world") is None


def test_conventions_differ_by_the_rotations_their_names_imply():
    """ENU from NWU is 90 deg about up (NWU's x, north, is ENU's y); NED from ENU swaps x and y and flips z."""
    quarter = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    np.testing.assert_allclose(rot.to_matrix(earth.q_between("enu", "nwu")), quarter, atol=1e-12)
    ned_from_enu = rot.to_matrix(earth.q_between("ned", "enu"))
    np.testing.assert_allclose(ned_from_enu, [[0, 1, 0], [1, 0, 0], [0, 0, -1]], atol=1e-12)
    for a in earth.CONVENTIONS:
        np.testing.assert_allclose(rot.multiply(earth.q_between(a, "ned"), earth.q_between("ned", a)), [1, 0, 0, 0], atol=1e-12)


def test_the_field_dips_by_its_inclination_and_points_north():
    f = earth.field_world_uT(48.0, math.radians(66.0), math.radians(-20.0))
    assert np.linalg.norm(f) == pytest.approx(48.0, rel=1e-12)
    assert earth.dip_deg(f, [0.0, 0.0, 1.0]) == pytest.approx(66.0, abs=1e-9)
    assert math.degrees(math.atan2(f[1], f[0])) == pytest.approx(-20.0, abs=1e-9)
    assert earth.dip_deg([10.0, 0.0, 10.0], [0.0, 0.0, 1.0]) == pytest.approx(-45.0, abs=1e-9)  # above the horizon: negative


@pytest.mark.parametrize("convention", earth.CONVENTIONS)
def test_heading_and_tilt_split_a_world_error_as_the_earth_frame_is_built(convention):
    """A q_world turned 2 deg about the true up and then tilted 0.5 deg: heading +2 (its sign kept), tilt 0.5; a turn of
    -179 deg stays -179 (not +181)."""
    truth = earth.q_world_earth(convention, 0.4)
    turned = rot.multiply(rot.from_rotvec([0.0, 0.0, math.radians(2.0)]), truth)
    tilted = rot.multiply(rot.from_rotvec([math.radians(0.5), 0.0, 0.0]), turned)
    heading, tilt = earth.heading_and_tilt_deg(tilted, truth, convention)
    assert heading == pytest.approx(2.0, abs=0.01) and tilt == pytest.approx(0.5, abs=1e-9)
    back = rot.multiply(rot.from_rotvec([0.0, 0.0, math.radians(-179.0)]), truth)
    assert earth.heading_and_tilt_deg(back, truth, convention) == pytest.approx((-179.0, 0.0), abs=1e-6)


# --- Wahba, least squares ---------------------------------------------------------------------------------------------


def test_kabsch_recovers_a_rigid_motion_with_weights_and_missing_markers():
    rng = np.random.default_rng(3)
    layout = rng.normal(size=(5, 3))
    r_true = Rotation.random(4, random_state=7)
    t_true = rng.normal(size=(4, 3))
    points = np.stack([r.apply(layout) + t for r, t in zip(r_true, t_true)])
    weights = np.ones((4, 5))
    weights[1, 0] = 0.0
    points[1, 0] = np.nan  # a missing marker carries no weight
    weights[2] = 0.0  # no marker at all: identity, NaN translation
    weights[3, 2] = 7.0  # a heavier marker, exact data: the same fit
    r, t = wahba.kabsch(layout, points, weights)
    for k in (0, 1, 3):
        np.testing.assert_allclose(r[k], r_true[k].as_matrix(), atol=1e-10)
        np.testing.assert_allclose(t[k], t_true[k], atol=1e-10)
    np.testing.assert_array_equal(r[2], np.eye(3))
    assert np.isnan(t[2]).all()
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-12)


def test_kabsch_weighs_noisy_markers_as_scipy_does():
    rng = np.random.default_rng(11)
    layout = rng.normal(size=(6, 3))
    w = rng.uniform(0.2, 3.0, size=6)
    r_true = Rotation.random(random_state=2)
    points = r_true.apply(layout) + 0.05 * rng.normal(size=(6, 3))
    r, t = wahba.kabsch(layout, points[None], w[None])
    ca = (w[:, None] * points).sum(0) / w.sum()
    cb = (w[:, None] * layout).sum(0) / w.sum()
    ref, _ = Rotation.align_vectors(points - ca, layout - cb, weights=w)
    np.testing.assert_allclose(r[0], ref.as_matrix(), atol=1e-10)
    np.testing.assert_allclose(t[0], ca - r[0] @ cb, atol=1e-10)


def test_a_mirror_image_is_fitted_by_a_proper_rotation():
    """Points that are a reflection of the layout (det -1 cross-covariance): Kabsch still returns det +1."""
    layout = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    r, _ = wahba.kabsch(layout, (layout * [1.0, 1.0, -1.0])[None], np.ones((1, 4)))
    assert np.linalg.det(r[0]) == pytest.approx(1.0, abs=1e-12)


def test_linear_map_nearest_rotation_and_excitation():
    rng = np.random.default_rng(5)
    m_true = Rotation.random(random_state=4).as_matrix() @ np.diag([1.01, 0.98, 1.0]) + 0.004 * rng.normal(size=(3, 3))
    b_true = np.array([0.1, -0.2, 0.05])
    x = rng.normal(size=(400, 3))
    w = rng.uniform(0.5, 2.0, size=400)
    m, b = wahba.linear_map(x, x @ m_true.T + b_true, w)
    np.testing.assert_allclose(m, m_true, atol=1e-10)
    np.testing.assert_allclose(b, b_true, atol=1e-10)
    near = wahba.nearest_rotation(m_true)
    u, _, vt = np.linalg.svd(m_true)
    np.testing.assert_allclose(near, u @ vt if np.linalg.det(u @ vt) > 0 else u @ np.diag([1, 1, -1]) @ vt, atol=1e-12)
    np.testing.assert_allclose(wahba.nearest_rotation(-np.eye(3)) @ wahba.nearest_rotation(-np.eye(3)).T, np.eye(3), atol=1e-12)
    assert np.linalg.det(wahba.nearest_rotation(np.diag([1.0, 1.0, -1.0]))) == pytest.approx(1.0)
    assert wahba.least_excited(x, w) > 0.8
    plane = x * [1.0, 1.0, 0.0]
    assert wahba.least_excited(plane, w) == pytest.approx(0.0, abs=1e-9)
    stretched = x * [1.0, 1.0, 0.5]  # half the spread along z: the ratio of RMS is about 0.5
    assert wahba.least_excited(stretched, np.ones(400)) == pytest.approx(0.5, abs=0.1)


# --- rates and the masked correlation ------------------------------------------------------------------------------


def test_body_rates_of_a_constant_rotation_and_nan_over_a_gap():
    t = np.arange(0.0, 10.0, 0.01)
    w_true = np.array([0.3, -0.2, 0.5])
    series = AttitudeSeries(t, rot.from_rotvec(np.outer(t, w_true)), parent="w", child="b")
    grid, w = body_rates(series, t[0], 50.0, 0.02, 0.05)
    np.testing.assert_allclose(grid, t[0] + np.arange(len(grid)) / 50.0)
    assert grid[-1] <= t[-1] < grid[-1] + 1 / 50.0
    inner = slice(10, -10)
    np.testing.assert_allclose(w[inner], np.tile(w_true, (len(grid) - 20, 1)), atol=1e-9)
    keep = (t < 4.0) | (t > 5.0)
    holed = AttitudeSeries(t[keep], series.q_wxyz[keep], parent="w", child="b")
    grid, w = body_rates(holed, t[0], 50.0, 0.02, 0.05)
    gap = (grid > 4.1) & (grid < 4.9)
    assert np.isnan(w[gap]).all() and np.isfinite(w[(grid > 1.0) & (grid < 3.5)]).all()


def test_the_analysis_grid_refuses_a_clock_jump_naming_the_sample():
    t = np.concatenate([np.arange(100) * 0.01, 86_400.0 + np.arange(100) * 0.01])
    with pytest.raises(ImubenchError, match="200 samples at 10 ms cover 2 s: a jump of 86399 s before this sample") as info:
        analysis_grid(t, 0.0, 100.0, "dev.csv")
    assert info.value.sample == 100 and info.value.source == "dev.csv"
    fine = analysis_grid(np.arange(200) * 0.01, 0.0, 100.0, "x")
    assert len(fine) == 200 and fine[1] == pytest.approx(0.01)


def test_masked_ncc_equals_a_loop_over_lags():
    rng = np.random.default_rng(9)
    x = rng.normal(size=40)
    y = np.roll(x, -3)[:30] + 0.1 * rng.normal(size=30)
    x[[5, 17]] = np.nan
    y[[2]] = np.nan
    lags, ncc = masked_ncc(x, y, min_count=10)
    assert lags[0] == -29 and lags[-1] == 39 and len(lags) == len(ncc)
    xm, ym = x - np.nanmean(x), y - np.nanmean(y)
    for lag, value in zip(lags, ncc):
        pairs = [(xm[j + lag], ym[j]) for j in range(len(y)) if 0 <= j + lag < len(x) and np.isfinite(x[j + lag]) and np.isfinite(y[j])]
        if len(pairs) < 10:
            assert value == -np.inf
            continue
        a, b = np.array(pairs).T
        assert value == pytest.approx(np.dot(a, b) / math.sqrt(np.dot(a, a) * np.dot(b, b)), abs=1e-9)
    assert lags[np.argmax(ncc)] == 3


# --- intervals, latency, the registry, the error -------------------------------------------------------------------


@pytest.mark.parametrize(("m", "level"), [(2, 0.95), (8, 0.95), (8, 0.9), (30, 0.99)])
def test_the_t_half_width_is_scipys_t_quantile_on_the_blocks_standard_error(m, level):
    draws = np.random.default_rng(m).normal(2.0, 0.3, size=500)
    expected = stats.t.ppf(0.5 + level / 2, m - 1) * np.std(draws, ddof=1) * math.sqrt(m / (m - 1))
    assert t_half_width(draws, m, level) == pytest.approx(expected, rel=1e-10)
    assert t_half_width(draws, 1, level) == 0.0


def test_a_declared_latency_in_every_form_it_may_take():
    assert parse_latency(0.004) == SensorLatency((0.004, 0.004, 0.004), 0.004, 0.004)
    assert parse_latency({"gyr": [0.001, 0.002, 0.003], "mag": 0.01}) == SensorLatency((0.001, 0.002, 0.003), 0.0, 0.01)
    assert parse_latency({"gyr": 0.002}) == SensorLatency((0.002,) * 3, 0.0, 0.0)
    assert parse_latency({}) == SensorLatency() and parse_latency(0) == SensorLatency()
    lat = parse_latency({"acc": 0.005})
    assert parse_latency(lat) == lat and parse_latency(lat.as_dict()) == lat
    assert lat.as_dict() == {"gyr": [0.0, 0.0, 0.0], "acc": 0.005, "mag": 0.0}
    with pytest.raises(ImubenchError, match=r"^devices.wb3.latency_s.gyr\[1\]: expected a latency in seconds in \[0, 1\), got 1.5$"):
        parse_latency({"gyr": [0.0, 1.5, 0.0]}, "devices.wb3.latency_s")
    with pytest.raises(ImubenchError, match=r"^latency_s: expected a latency in seconds in \[0, 1\), got 1.0$"):
        parse_latency(1.0)
    with pytest.raises(ImubenchError, match=r"unknown sensors \['baro'\] \(known: gyr, acc, mag\)"):
        parse_latency({"baro": 0.1})
    with pytest.raises(ImubenchError, match="got 4"):
        parse_latency({"gyr": [0.0] * 4})
    with pytest.raises(ImubenchError, match="expected seconds, or an object"):
        parse_latency(True)


def test_the_registry_finds_builtins_and_additions_and_refuses_the_rest():
    reg = Registry("imubench.test_nothing", {"pi": "math:pi", "tau": "math:tau"}, "constant")
    assert reg["pi"] == math.pi and "pi" in reg and "nope" not in reg and 3 not in reg
    assert list(reg) == ["pi", "tau"] and len(reg) == 2 and reg.targets() == {"pi": "math:pi", "tau": "math:tau"}
    reg.add("e", math.e)
    assert reg["e"] == math.e and len(reg) == 3 and reg.targets()["e"] == "(registered in this process)"
    with pytest.raises(ImubenchError, match="an constant 'e' is registered already"):
        reg.add("e", 2.0)
    with pytest.raises(ImubenchError, match="registered already"):
        reg.add("pi", 3.0)
    reg.remove("e")
    assert "e" not in reg
    with pytest.raises(ImubenchError, match="'e' was not registered in this process"):
        reg.remove("e")
    with pytest.raises(KeyError):
        reg["nope"]
    with pytest.raises(ImubenchError, match=r"unknown constant 'nope': expected one of \['pi', 'tau'\]"):
        reg.get_or_raise("nope")
    backwards = Registry("imubench.test_nothing", {"tau": "math:tau", "pi": "math:pi"}, "constant")
    with pytest.raises(ImubenchError, match=r"expected one of \['tau', 'pi'\]"):
        backwards.get_or_raise("nope")
    with pytest.raises(ImubenchError, match=r"expected one of \['pi', 'tau'\]"):
        backwards.get_or_raise("nope", sort=True)
    typed = Registry("imubench.test_nothing", {"pi": "math:pi"}, "string", kind=str)
    with pytest.raises(ImubenchError, match="the string 'pi' must be a str whose name is 'pi', got 3.14"):
        typed["pi"]


def test_the_project_error_is_one_line_naming_where():
    err = ImubenchError("expected a number", source="a.csv", line=4)
    assert str(err) == "a.csv: line 4: expected a number" and err.line == 4 and err.sample is None
    assert str(ImubenchError("bad", sample=7)) == "sample 7: bad"
    assert str(ImubenchError("bad")) == "bad"
    moved = ImubenchError("bad", source="s", sample=3, option="rig").located(line=9)
    assert str(moved) == "s: line 9: bad" and moved.sample is None and moved.option == "rig"
    kept = ImubenchError("bad", source="s", sample=3).located(source="t.csv")
    assert str(kept) == "t.csv: sample 3: bad"
    assert isinstance(err, ValueError)
