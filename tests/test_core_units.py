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


# --- series: every refusal says exactly what was wrong, where --------------------------------------------------------

T4 = np.arange(4) * 0.01
Q4 = np.tile([1.0, 0.0, 0.0, 0.0], (4, 1))
G4 = np.zeros((4, 3))
A4 = np.tile([0.0, 0.0, 9.81], (4, 1))
M4 = np.tile([20.0, 0.0, -40.0], (4, 1))


def _att(**kw):
    args = {"t_s": T4, "q_wxyz": Q4, "parent": "w", "child": "b", "source": "f.csv"} | kw
    return AttitudeSeries(**args)


def _imu(**kw):
    from imubench.core.series import ImuSeries

    args = {"t_s": T4, "gyr_rad_s": G4, "acc_m_s2": A4, "mag_uT": M4, "source": "f.csv"} | kw
    return ImuSeries(**args)


def _markers(**kw):
    from imubench.core.series import MarkerSeries

    args = {"t_s": T4, "positions_m": np.ones((4, 2, 3)), "names": ("a", "b"), "source": "f.csv"} | kw
    return MarkerSeries(**args)


def _with(array, at, value):
    out = np.array(array, dtype=float)
    out[at] = value
    return out


@pytest.mark.parametrize(("make", "message"), [
    (lambda: _att(t_s=np.zeros((2, 2)), q_wxyz=Q4[:2]), "f.csv: expected a 1-D vector of timestamps in seconds, got shape (2, 2)"),
    (lambda: _att(t_s=np.empty(0), q_wxyz=np.empty((0, 4))), "f.csv: expected at least 1 samples, got 0"),
    (lambda: _imu(t_s=T4[:1], gyr_rad_s=G4[:1], acc_m_s2=A4[:1], mag_uT=M4[:1]), "f.csv: expected at least 2 samples, got 1"),
    (lambda: _att(t_s=_with(T4, 2, np.nan)), "f.csv: sample 2: expected a finite timestamp, got nan"),
    (lambda: _att(t_s=_with(T4, 1, 2e11)), "f.csv: sample 1: expected a time in seconds within +-1e+10 (Unix time, or from a start), "
                                           "got 2e+11 (milliseconds or nanoseconds given as seconds?)"),
    (lambda: _att(t_s=_with(T4, 2, 0.01)), "f.csv: sample 2: expected strictly increasing timestamps, got duplicated time 0.01 s after 0.01 s"),
    (lambda: _att(t_s=_with(T4, 3, 0.0)), "f.csv: sample 3: expected strictly increasing timestamps, got decreasing time 0.0 s after 0.02 s"),
    (lambda: _att(q_wxyz=Q4[:3]), "f.csv: expected quaternions of shape (4, 4), got (3, 4)"),
    (lambda: _att(gap_t_s=[0.5, np.inf]), "f.csv: expected finite gap timestamps"),
    (lambda: _att(masks={"m": np.ones(3, bool)}), "f.csv: expected mask 'm' to be a boolean vector of length 4, got bool (3,)"),
    (lambda: _att(masks={"m": np.ones(4)}), "f.csv: expected mask 'm' to be a boolean vector of length 4, got float64 (4,)"),
    (lambda: _att(q_wxyz=Q4 * 2.0), "f.csv: sample 0: expected a unit quaternion [w, x, y, z] (norm 1 +- 0.01), got norm 2"),
    (lambda: _att(positions_m=np.zeros((4, 2))), "f.csv: expected positions of shape (4, 3), got (4, 2)"),
    (lambda: _att(positions_m=_with(np.zeros((4, 3)), (2, 1), np.inf)), "f.csv: sample 2: expected finite positions (NaN where unknown)"),
    (lambda: _att(cov_rad2=np.zeros((4, 3))), "f.csv: expected attitude covariances of shape (4, 3, 3), got (4, 3)"),
    (lambda: _att(cov_rad2=_with(np.zeros((4, 3, 3)), (3, 0, 0), np.nan)), "f.csv: sample 3: expected finite attitude covariances"),
    (lambda: _imu(mag_units="gauss"), "f.csv: magnetometer units: expected one of uT, arbitrary, got 'gauss'"),
    (lambda: _imu(gyr_rad_s=G4[:3]), "f.csv: expected gyro rates in rad/s (deg/s given?) of shape (4, 3), got (3, 3)"),
    (lambda: _imu(gyr_rad_s=_with(G4, (1, 2), np.nan)), "f.csv: sample 1: expected finite gyro rates in rad/s (deg/s given?), got nan"),
    (lambda: _imu(gyr_rad_s=_with(G4, (2, 0), 150.0)), "f.csv: sample 2: expected gyro rates in rad/s (deg/s given?) within +-100, got 150"),
    (lambda: _imu(acc_m_s2=A4 / 9.81), "f.csv: median accelerometer norm is 1: expected m/s^2 (about 9.80665 at rest; g given?)"),
    (lambda: _imu(acc_m_s2=_with(A4, (0, 0), -1e4)), "f.csv: sample 0: expected specific force in m/s^2 within +-5000, got -10000"),
    (lambda: _imu(mag_uT=M4 / 100.0), "f.csv: median magnetometer norm is 0.4472: expected microtesla (Earth's field is 25-65; a magnetometer "
                                      "in other units, or normalised: declare its mag_units arbitrary, in the manifest or to the reader)"),
    (lambda: _imu(mag_uT=M4 * 100.0), "f.csv: median magnetometer norm is 4472: expected microtesla (Earth's field is 25-65; a magnetometer "
                                      "in other units, or normalised: declare its mag_units arbitrary, in the manifest or to the reader)"),
    (lambda: _imu(mag_uT=_with(M4, (1, 1), 2e5)), "f.csv: sample 1: expected magnetic field in microtesla within +-100000, got 200000"),
    (lambda: _imu(mag_uT=np.zeros((4, 3)), mag_units="arbitrary"), "f.csv: the magnetometer's median norm is 0: no direction to use"),
    (lambda: _imu(mag_uT=_with(M4, (2, 2), np.inf), mag_units="arbitrary"),
     "f.csv: sample 2: expected finite magnetic field (arbitrary units), got inf"),
    (lambda: _markers(positions_m=np.ones((4, 3, 3))), "f.csv: expected marker positions of shape (4, 2, 3), got (4, 3, 3)"),
    (lambda: _markers(names=("a", "a")), "f.csv: expected unique, non-empty marker names, got ['a', 'a']"),
    (lambda: _markers(names=("a", "")), "f.csv: expected unique, non-empty marker names, got ['a', '']"),
    (lambda: _markers(positions_m=_with(np.ones((4, 2, 3)), (3, 1, 0), np.inf)), "f.csv: sample 3: expected finite marker positions (NaN marks a gap)"),
    (lambda: _markers(positions_m=_with(np.ones((4, 2, 3)), (2, 1, 1), np.nan)),
     "f.csv: sample 2: marker 'b' has only some coordinates missing: expected x, y, z all present or all missing"),
    (lambda: _markers(positions_m=np.full((4, 2, 3), 1500.0)), "f.csv: median marker coordinate is 1500: expected metres (millimetres given?)"),
])
def test_a_series_refuses_bad_input_saying_exactly_what_and_where(make, message):
    with pytest.raises(ImubenchError) as info:
        make()
    assert str(info.value) == message


def test_a_series_keeps_what_it_is_given_frozen_and_says_its_units():
    att = _att(q_wxyz=-Q4 * 1.005, gap_t_s=[0.5, 0.2], masks={"m": np.array([1, 0, 1, 0], bool)}, positions_m=np.ones((4, 3)))
    np.testing.assert_allclose(np.abs(att.q_wxyz), Q4)  # normalised (within the rounding a file may hold), the same rotation
    assert np.allclose(np.abs(att.q_wxyz[:, 0]), 1.0) and list(att.gap_t_s) == [0.2, 0.5] and not att.q_wxyz.flags.writeable
    assert not att.masks["m"].flags.writeable and not att.positions_m.flags.writeable and len(att) == 4
    cov = np.zeros((4, 3, 3), dtype=np.float32)
    owned = _att(cov_rad2=cov)
    assert owned.cov_rad2 is cov and owned.cov_rad2.dtype == np.float32 and not cov.flags.writeable  # frozen where it is
    view = np.zeros((8, 3, 3))[:4]
    assert _att(cov_rad2=view).cov_rad2 is not view  # a view of another array is copied
    assert _att(cov_rad2=np.zeros((4, 3, 3), dtype=int)).cov_rad2.dtype == np.float64
    imu = _imu()
    assert imu.mag_units == "uT" and imu.has_mag and not imu.gyr_rad_s.flags.writeable and len(imu) == 4
    assert _imu(mag_uT=None).mag_units == "uT" and not _imu(mag_uT=None).has_mag
    arbitrary = _imu(mag_uT=M4 / 1000.0, mag_units="arbitrary")
    assert arbitrary.mag_units == "nominal" and np.median(np.linalg.norm(arbitrary.mag_uT, axis=1)) == pytest.approx(50.0)
    win = imu.window(1, 3)
    assert len(win) == 2 and win.t_s[0] == T4[1] and win.source == "f.csv" and win.mag_units == "uT"
    sub = att.subset(np.array([True, False, True, True]))
    assert len(sub) == 3 and list(sub.masks["m"]) == [True, True, False] and sub.positions_m.shape == (3, 3)
    markers = _markers(positions_m=_with(np.ones((4, 2, 3)), (1, 0), np.nan))
    assert markers.visible.tolist() == [[True, True], [False, True], [True, True], [True, True]] and markers.index("b") == 1
    with pytest.raises(ImubenchError, match=r"^f.csv: no marker 'c': the markers are \['a', 'b'\]$"):
        markers.index("c")


def test_a_files_repeated_stamps_and_loose_quaternions_are_kept_with_a_finding():
    from imubench.core.series import as_recorded_quaternions, as_recorded_stamps

    keep, found = as_recorded_stamps([0.0, 0.01, 0.01, 0.02, 0.02, 0.02, 0.03])
    assert keep.tolist() == [0, 1, 3, 6] and found == [{"check": "duplicated_stamps", "message":
        "3 sample(s) repeat the stamp before them, the first at sample 2 (0.01 s): each dropped, the first sample of a stamp kept"}]
    assert as_recorded_stamps([0.0, 0.1])[1] == [] and as_recorded_stamps([0.0])[0].tolist() == [0]
    q = np.array([[1.04, 0.0, 0.0, 0.0], [np.nan] * 4, [0.0, 0.0, 0.0, 1.0], [0.0, 0.97, 0.0, 0.0]])
    out, found = as_recorded_quaternions(q, "v.csv")
    np.testing.assert_allclose(out[[0, 2, 3]], [[1, 0, 0, 0], [0, 0, 0, 1], [0, 1, 0, 0]])
    assert np.isnan(out[1]).all()
    assert found == [{"check": "quaternion_norm", "message": "2 quaternion(s) have a norm off 1 by more than 0.01, the first at sample 0, "
                                                            "the furthest 1.04 at sample 0: normalised (their direction kept)"}]
    assert as_recorded_quaternions(q[[2]], "v.csv")[1] == []
    with pytest.raises(ImubenchError) as info:
        as_recorded_quaternions(np.array([[1.0, 0, 0, 0], [0.5, 0, 0, 0]]), "v.csv")
    assert str(info.value) == "v.csv: sample 1: expected a unit quaternion [w, x, y, z] (norm 1 +- 0.1 as a file holds it), got norm 0.5"


# core.threads: the jobs a thread each, in order, and never a pool within a pool


def _thread_name() -> str:
    import threading

    return threading.current_thread().name


def test_jobs_run_at_once_on_threads_of_their_own_and_come_back_in_order(monkeypatch):
    import os
    import threading

    from imubench.core import threads

    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    meet = threading.Barrier(2, timeout=10)  # both jobs must be running at once to pass it

    def job(k):
        def run():
            meet.wait()
            return k, _thread_name()
        return run

    out = threads.in_threads([job(0), job(1)])
    assert [k for k, _ in out] == [0, 1]
    names = [name for _, name in out]
    assert len(set(names)) == 2 and all(name.startswith("imubench-jobs") for name in names) and _thread_name() not in names
    import time

    def overlapping(k):  # each long enough that a pool of more threads than cores would start one per job
        def run():
            time.sleep(0.05)
            return k, _thread_name()
        return run

    five = threads.in_threads([overlapping(k) for k in range(5)])  # more jobs than cores: the cores' threads, no more
    assert [k for k, _ in five] == list(range(5)) and len({n for _, n in five}) <= 2  # a pool of more would start one per job


@pytest.mark.parametrize("case", ["disabled", "one core", "one job", "no cpu count"])
def test_jobs_run_one_after_the_other_in_the_callers_thread(monkeypatch, case):
    import os

    from imubench.core import threads

    monkeypatch.setattr(os, "cpu_count", {"one core": lambda: 1, "no cpu count": lambda: None}.get(case, lambda: 2))
    jobs = [lambda: _thread_name()] * (1 if case == "one job" else 3)
    assert threads.in_threads(jobs, enabled=case != "disabled") == [_thread_name()] * len(jobs)


def test_a_job_that_runs_jobs_runs_them_itself_and_the_pool_is_there_again_after(monkeypatch):
    import os

    from imubench.core import threads

    monkeypatch.setattr(os, "cpu_count", lambda: 2)

    def outer():
        me = _thread_name()
        inner = threads.in_threads([_thread_name, _thread_name])
        return me, inner

    (me0, inner0), (me1, inner1) = threads.in_threads([outer, outer])
    assert inner0 == [me0, me0] and inner1 == [me1, me1]  # no pool within a pool
    def failing():
        raise RuntimeError("inside")
    with pytest.raises(RuntimeError, match="inside"):
        threads.in_threads([failing, _thread_name])
    again = threads.in_threads([_thread_name, _thread_name])  # the worker's busy mark was taken back
    assert all(name.startswith("imubench-jobs") for name in again)
    inner_after = threads.in_threads([lambda: threads.in_threads([_thread_name, _thread_name]), _thread_name])[0]
    assert len(set(inner_after)) == 1


def test_the_first_jobs_error_is_raised_as_one_after_the_other_would_raise_it(monkeypatch):
    import os
    import time

    from imubench.core import threads

    monkeypatch.setattr(os, "cpu_count", lambda: 2)

    def slow_value_error():
        time.sleep(0.2)
        raise ValueError("first")

    def quick_key_error():
        raise KeyError("second")

    with pytest.raises(ValueError, match="first"):
        threads.in_threads([slow_value_error, quick_key_error])
    with pytest.raises(KeyError):
        threads.in_threads([lambda: 1, quick_key_error])


def test_devices_take_a_thread_each_up_to_twenty_minutes_at_200_hz():
    from imubench.core import threads

    assert threads.THREAD_SAMPLES == 20 * 60 * 200
    assert threads.worth_threads(threads.THREAD_SAMPLES) and not threads.worth_threads(threads.THREAD_SAMPLES + 1)
    assert threads.worth_threads(0)


def test_stamp_jitter_is_the_distance_from_one_rates_straight_line():
    """Against scipy's line through (index, time): the slope is the interval, the residuals' largest and RMS."""
    from imubench.core.series import stamp_jitter

    rng = np.random.default_rng(8)
    assert stamp_jitter(np.arange(500) * 0.01)[0] == pytest.approx(0.01, rel=1e-12)
    assert max(stamp_jitter(np.arange(500) * 0.01 + 3.0)[1:]) < 1e-12
    t = 2.0 + np.arange(800) * 0.004 + rng.normal(0.0, 5e-4, 800)
    t[100] += 0.01  # one late stamp
    fit = stats.linregress(np.arange(800), t)
    res = t - (fit.intercept + fit.slope * np.arange(800))
    interval, largest, rms = stamp_jitter(t)
    assert interval == pytest.approx(fit.slope, rel=1e-9)
    assert largest == pytest.approx(np.abs(res).max(), rel=1e-9) and largest == pytest.approx(abs(res[100]), rel=1e-9)
    assert rms == pytest.approx(np.sqrt(np.mean(res**2)), rel=1e-9)


def test_spans_are_the_runs_long_enough_with_near_ones_joined():
    from imubench.core.filters import spans

    t = np.arange(20) / 10.0
    bad = np.zeros(20, bool)
    bad[[2, 3, 4]] = True  # 0.2-0.4: 0.2 s long
    bad[[6]] = True  # 0.6 alone: 0 s long
    bad[[12, 13]] = True  # 1.2-1.3
    assert spans(t, bad, 0.15) == ((0.2, 0.4),)
    assert spans(t, bad, 0.0) == ((0.2, 0.4), (0.6, 0.6), (1.2, 1.3))
    assert spans(t, bad, 0.0, join_s=0.2) == ((0.2, 0.6), (1.2, 1.3))  # 0.6 is 0.2 s after 0.4: joined
    assert spans(t, bad, 0.0, join_s=0.19) == ((0.2, 0.4), (0.6, 0.6), (1.2, 1.3))
    assert spans(t, bad, 0.35, join_s=0.2) == ((0.2, 0.6),)  # the length judged after joining (each run alone is shorter)
    assert spans(t, bad, 0.0, join_s=1.0) == ((0.2, 1.3),)
    assert spans(t, np.zeros(20, bool), 0.0) == ()
    every = spans(t, np.ones(20, bool), 0.0)
    assert every == ((0.0, 1.9),) and all(isinstance(v, float) for v in every[0])


def test_a_files_quaternion_norms_are_judged_at_the_edges_of_their_tolerances():
    from imubench.core.series import RECORDED_NORM_TOLERANCE, as_recorded_quaternions

    assert RECORDED_NORM_TOLERANCE == 0.1
    q = np.array([[1.0, 0, 0, 0], [0.0, 1.03, 0, 0], [0, 0, 0.92, 0], [0, 0, 0, 1.005], [1.0999, 0, 0, 0]])
    out, found = as_recorded_quaternions(q, "v.csv")
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-15)
    # the first loose one (off by more than 0.01) is sample 1; the furthest is sample 4 (0.0999), not 2 (0.08)
    assert found[0]["message"] == ("3 quaternion(s) have a norm off 1 by more than 0.01, the first at sample 1, the furthest 1.1 at "
                                   "sample 4: normalised (their direction kept)")
    assert as_recorded_quaternions(np.array([[1.0099, 0, 0, 0]]), "v.csv")[1] == []  # within a rounding: no finding
    for norm in (1.1001, 0.8999, np.inf):
        with pytest.raises(ImubenchError, match="sample 1: expected a unit quaternion"):
            as_recorded_quaternions(np.array([[1.0, 0, 0, 0], [norm, 0, 0, 0]]), "v.csv")
    for odd in (np.zeros((0, 4)), np.ones((3, 3)), np.ones(4)):  # not a table of quaternions: left to the series' own check
        back, none = as_recorded_quaternions(odd, "v.csv")
        assert none == [] and back.shape == odd.shape


def test_the_analysis_grid_allows_a_span_up_to_twice_what_the_samples_cover_and_some():
    """The limit is 2 x fs x covered + 10 fs + 1000 grid points: a span of 100 samples at 10 ms (1 s covered) may reach
    2 x 100 x 1 + 1000 + 1000 = 2200 points (22 s) and not more."""
    t = np.concatenate([np.arange(99) * 0.01, [21.99]])
    assert len(analysis_grid(t, 0.0, 100.0, "x")) == 2200
    with pytest.raises(ImubenchError, match="a jump of"):
        analysis_grid(np.concatenate([np.arange(99) * 0.01, [22.02]]), 0.0, 100.0, "x")
    grid = analysis_grid(np.arange(50) * 0.02 + 5.0, 4.5, 50.0, "x")
    assert grid[0] == 4.5 and grid[-1] == pytest.approx(5.98) and len(grid) == 75  # from t0, at 1 / fs, to the last sample


def test_kabsch_is_scipys_weighted_fit_proper_even_for_a_mirror_and_an_unseen_frame_is_the_identity():
    """Against scipy's align_vectors on the weighted-centred points (the same least squares), frame by frame: unequal
    weights, a NaN where a weight is 0, points that are the layout's mirror image (a proper rotation still), and a
    frame with no weight (the identity, NaN translation)."""
    rng = np.random.default_rng(21)
    layout = rng.normal(size=(5, 3)) * 0.2
    truth = Rotation.random(4, random_state=rng)
    pts = np.stack([truth[k].apply(layout) + rng.normal(size=3) for k in range(4)]) + rng.normal(0, 0.01, (4, 5, 3))
    pts[2] = pts[2] * [1.0, 1.0, -1.0]  # a mirror image: no rotation makes it, the nearest proper one is fitted
    w = rng.uniform(0.2, 2.0, (4, 5))
    w[1, 3] = 0.0
    pts[1, 3] = np.nan
    w[3] = 0.0
    r, t = wahba.kabsch(layout, pts, w)
    for k in range(3):
        ca = np.sum(w[k, :, None] * np.nan_to_num(pts[k]), axis=0) / w[k].sum()
        cb = np.sum(w[k, :, None] * layout, axis=0) / w[k].sum()
        keep = w[k] > 0
        expected, _ = Rotation.align_vectors(pts[k, keep] - ca, layout[keep] - cb, weights=w[k, keep])
        np.testing.assert_allclose(r[k], expected.as_matrix(), atol=1e-9)
        np.testing.assert_allclose(t[k], ca - r[k] @ cb, atol=1e-12)
        assert np.linalg.det(r[k]) == pytest.approx(1.0)
    np.testing.assert_array_equal(r[3], np.eye(3))
    assert np.isnan(t[3]).all() and np.isfinite(t[:3]).all()


def test_normalized_takes_norms_within_the_tolerance_and_names_the_first_sample_beyond():
    q = np.array([[1.0, 0, 0, 0], [0, 1.0099, 0, 0], [0, 0, 0.9901, 0]])
    np.testing.assert_allclose(np.linalg.norm(rot.normalized(q), axis=1), 1.0, atol=1e-15)
    for norm in (1.0101, 0.9899, 0.0, np.nan, np.inf, 1e300):
        bad = np.vstack([q, [[norm, 0, 0, 0]], [[5.0, 0, 0, 0]]])
        with pytest.raises(ImubenchError, match="sample 3: expected a unit quaternion") as info:
            rot.normalized(bad, source="q.csv")
        assert info.value.source == "q.csv" and info.value.sample == 3
    assert rot.normalized(q, tolerance=0.02).shape == (3, 4)
    with pytest.raises(ImubenchError, match="norm 1 \\+- 0.001"):
        rot.normalized(q, tolerance=0.001)
    with pytest.raises(ImubenchError, match=r"shape \(\.\.\., 4\), got \(3, 3\)"):
        rot.normalized(np.ones((3, 3)))
    one = rot.normalized([2.0 ** -0.5, 0, 2.0 ** -0.5, 0])
    assert one.shape == (4,)
    with pytest.raises(ImubenchError) as info:
        rot.normalized([2.0, 0, 0, 0])
    assert info.value.sample is None  # one quaternion: no sample to name
    stacked = np.tile(q, (2, 1, 1))
    stacked[1, 2] = [3.0, 0, 0, 0]
    with pytest.raises(ImubenchError) as info:
        rot.normalized(stacked)
    assert info.value.sample == 1  # the first axis names the sample


@pytest.mark.parametrize(("value", "where"), [
    ({"acc": -0.001}, "x.acc"), ({"mag": 1.0}, "x.mag"), ({"acc": True}, "x.acc"), ({"mag": "0.01"}, "x.mag"), ({"gyr": None}, "x.gyr"),
    ({"gyr": [0.0, 0.0, -1e-9]}, r"x.gyr\[2\]"), (-0.5, "x"), (float("nan"), "x"), (float("inf"), "x"),
])
def test_every_sensors_latency_is_seconds_in_zero_to_one_named_where_it_is_not(value, where):
    with pytest.raises(ImubenchError, match=rf"^{where}: expected a latency in seconds in \[0, 1\), got "):
        parse_latency(value, "x")


def test_a_latency_just_under_a_second_and_a_gyro_tuple_are_taken_as_given():
    assert parse_latency({"gyr": (0.0, 0.5, 0.999), "acc": 0.999, "mag": 0}) == SensorLatency((0.0, 0.5, 0.999), 0.999, 0.0)
    lat = parse_latency({"gyr": [0, 0, 0]})  # integers, read as floats
    assert all(isinstance(v, float) for v in (*lat.gyr_s, lat.acc_s, lat.mag_s))
    with pytest.raises(ImubenchError, match=r"^x.gyr: expected one latency or three \(x, y, z\), got 2$"):
        parse_latency({"gyr": [0.001, 0.002]}, "x")
    with pytest.raises(ImubenchError, match=r"^x: expected seconds, or an object with gyr, acc, mag, got \[0.1\]$"):
        parse_latency([0.1], "x")
    with pytest.raises(ImubenchError, match=r"^x: unknown sensors \['baro', 'temp'\]"):
        parse_latency({"temp": 0.1, "baro": 0.1, "acc": 0.0}, "x")


def test_a_weighted_linear_map_and_the_axes_spread_against_their_definitions():
    rng = np.random.default_rng(31)
    x = rng.normal(size=(400, 3)) * [1.0, 0.5, 0.2]
    m_true, b_true = rng.normal(size=(3, 3)), rng.normal(size=3)
    w = rng.uniform(0.1, 3.0, 400)
    y = x @ m_true.T + b_true + rng.normal(0, 0.05, (400, 3)) * (1 / np.sqrt(w))[:, None]
    m, b = wahba.linear_map(x, y, w)
    design = np.hstack([x, np.ones((400, 1))])
    W = np.diag(w)
    coef = np.linalg.solve(design.T @ W @ design, design.T @ W @ y)  # the weighted normal equations
    np.testing.assert_allclose(m, coef[:3].T, atol=1e-10)
    np.testing.assert_allclose(b, coef[3], atol=1e-10)
    flat = np.column_stack([x[:, 0], x[:, 1], np.zeros(400)])  # z unexcited: the minimum-norm map has no z column
    assert np.allclose(wahba.linear_map(flat, y, w)[0][:, 2], 0.0, atol=1e-9)
    # the spread: sqrt(least / most weighted scatter eigenvalue) about the weighted mean
    c = x - w @ x / w.sum()
    ev = np.linalg.eigvalsh((c * w[:, None]).T @ c)
    assert wahba.least_excited(x, w) == pytest.approx(np.sqrt(ev[0] / ev[2]), rel=1e-12)
    assert wahba.least_excited(flat, w) == pytest.approx(0.0, abs=1e-7)
    assert wahba.least_excited(x + [5.0, -3.0, 2.0], w) == pytest.approx(wahba.least_excited(x, w), rel=1e-9)  # about the mean
    iso = rng.normal(size=(20000, 3))
    assert wahba.least_excited(iso, np.ones(20000)) > 0.95
    r = wahba.nearest_rotation(Rotation.from_rotvec([0.2, -0.3, 0.4]).as_matrix() * 1.3 + 0.01)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    mirror = wahba.nearest_rotation(np.diag([1.0, 1.0, -1.0]) * 2.0)
    assert np.linalg.det(mirror) == pytest.approx(1.0)  # a proper rotation even for a mirror


def test_body_rates_are_known_only_where_a_central_difference_and_half_the_kernel_are():
    """On a constant-rate series with a hole: the rate in the body frame where known, NaN across the hole (and where
    the smoothing has under half its weight on known samples), the grid from t0 at 1 / fs."""
    t = np.concatenate([np.arange(0, 3, 0.01), np.arange(4, 6, 0.01)])
    w = np.array([0.3, -0.2, 0.5])
    q = rot.from_rotvec(np.outer(t, w))
    s = AttitudeSeries(t, q, "w", "b")
    grid, rates = body_rates(s, 0.0, 50.0, 0.05, 0.1)
    assert grid[0] == 0.0 and grid[1] == pytest.approx(0.02) and grid[-1] == pytest.approx(5.98)
    hole = (grid > 3.0) & (grid < 4.0)
    assert np.isnan(rates[hole]).all()
    inside = ((grid > 0.2) & (grid < 2.8)) | ((grid > 4.2) & (grid < 5.8))
    np.testing.assert_allclose(rates[inside], np.tile(w, (inside.sum(), 1)), atol=1e-9)  # constant rate: the body rate itself
    lags, ncc = masked_ncc(np.linalg.norm(np.nan_to_num(rates, nan=0.0), axis=1), np.linalg.norm(np.nan_to_num(rates, nan=0.0), axis=1), 10)
    assert lags[np.argmax(ncc)] == 0


def test_stages_add_up_the_time_of_a_stage_entered_twice_in_the_order_first_run_even_through_an_error(monkeypatch):
    import time

    from imubench.core.stages import Stages

    clock = iter([10.0, 10.5, 11.0, 13.0, 20.0, 20.25])
    monkeypatch.setattr(time, "perf_counter", lambda: next(clock))
    stages = Stages()
    with stages("read"):
        pass
    with stages("fit"):
        pass
    with pytest.raises(RuntimeError), stages("read"):
        raise RuntimeError("inside")
    assert list(stages.seconds) == ["read", "fit"]
    assert stages.seconds == {"read": 0.75, "fit": 2.0}


def test_the_t_quantile_and_its_distribution_are_scipys_for_every_dof_and_level():
    from imubench.core.intervals import _t_two_sided, t_quantile

    for dof in list(range(1, 41)) + [55, 100, 333]:
        for p in (0.55, 0.6, 0.75, 0.8, 0.9, 0.95, 0.975, 0.99, 0.995, 0.999, 0.99999):
            assert t_quantile(dof, p) == pytest.approx(stats.t.ppf(p, dof), rel=1e-11), (dof, p)
        # just above the median the quantile is (2p - 1) / (2 f(0)) to O(t^2), where scipy's own is good to 4e-4 only
        density0 = math.exp(math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2) - 0.5 * math.log(dof * math.pi))
        assert t_quantile(dof, 0.5000001) == pytest.approx((2 * 0.5000001 - 1) / (2 * density0), rel=1e-9), dof
        for t in (0.0, 0.01, 0.3, 1.0, 2.5, 7.0, 40.0):
            assert _t_two_sided(t, dof) == pytest.approx(2.0 * stats.t.cdf(t, dof) - 1.0, abs=1e-13), (dof, t)
    assert t_quantile(7, 0.5) == 0.0 and t_quantile(np.int64(4), 0.9) == pytest.approx(stats.t.ppf(0.9, 4), rel=1e-11)
    for dof, p, what in ((0, 0.9, "dof"), (2.0, 0.9, "dof"), (-3, 0.9, "dof"), (5, 0.49, "p"), (5, 1.0, "p")):
        with pytest.raises(ValueError, match=f"^{what}: expected"):
            t_quantile(dof, p)


@pytest.mark.parametrize("n", [2, 3, 5, 12])
def test_the_mean_t_interval_is_scipys(n):
    from imubench.core.intervals import mean_t_interval

    v = np.random.default_rng(n).normal(1.0, 0.4, n)
    mean, lo, hi = mean_t_interval(v, 0.9)
    expected = stats.t.interval(0.9, n - 1, loc=v.mean(), scale=stats.sem(v))
    assert mean == pytest.approx(v.mean()) and (lo, hi) == pytest.approx(expected, rel=1e-10)
    one = mean_t_interval(v[:1], 0.95)
    assert one[0] == v[0] and np.isnan(one[1]) and np.isnan(one[2])
    assert np.isnan(mean_t_interval(np.array([]), 0.95)[0])


def test_the_optimal_block_is_one_without_correlation_and_near_its_ar1_limit_with_it():
    from imubench.core.intervals import optimal_block

    rng = np.random.default_rng(3)
    assert optimal_block(rng.normal(size=9)) == 1.0 and optimal_block(np.ones(500)) == 1.0
    assert optimal_block(rng.normal(size=5000)) < 3.0
    n, phi = 20000, 0.8
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0]
    for k in range(1, n):
        x[k] = phi * x[k - 1] + e[k]
    limit = (1.5 * (2 * phi / (1 - phi**2)) ** 2) ** (1 / 3) * n ** (1 / 3)
    assert optimal_block(x) == pytest.approx(limit, rel=0.2)
    walk = np.cumsum(rng.normal(size=400))  # no decay at all: capped at min(3 sqrt(n), n / 3)
    assert optimal_block(walk) <= np.ceil(min(3 * np.sqrt(400), 400 / 3))


@pytest.mark.parametrize("convention", ["enu", "ned", "nwu"])
def test_an_earth_frame_from_north_and_up_has_its_axes_where_its_convention_says(convention):
    """Its columns, world coordinates: ENU = (east, north, up), NED = (north, east, down), NWU = (north, west, up), with
    north the field's horizontal part (the dip removed) and up made a unit vector."""
    up = np.array([0.02, -0.01, 1.0])
    u = up / np.linalg.norm(up)
    field = np.array([0.3, 0.9, -0.8])  # dips down
    n = field - (field @ u) * u
    n /= np.linalg.norm(n)
    e = np.cross(n, u)
    r = rot.to_matrix(earth.q_world_earth_from(convention, field, up * 3.0))
    expected = {"enu": (e, n, u), "ned": (n, e, -u), "nwu": (n, -e, u)}[convention]
    np.testing.assert_allclose(r, np.column_stack(expected), atol=1e-12)
    with pytest.raises(ImubenchError, match="magnetic north is vertical here"):
        earth.q_world_earth_from(convention, up * 2.0, up)
    with pytest.raises(ImubenchError, match="unknown earth frame convention 'xyz'"):
        earth.q_world_earth_from("xyz", field, up)


def test_heading_and_tilt_split_a_world_error_into_its_twist_about_up_and_the_ups_angle():
    truth = rot.from_rotvec([0.1, -0.2, 0.7])
    for convention in ("enu", "ned", "nwu"):
        up = rot.rotate(truth, earth.up_in(convention))
        twisted = rot.multiply(rot.from_rotvec(np.radians(3.0) * up), truth)  # 3 deg about the true up: heading only
        assert earth.heading_and_tilt_deg(twisted, truth, convention) == pytest.approx((3.0, 0.0), abs=1e-9)
        back = rot.multiply(rot.from_rotvec(np.radians(-179.0) * up), truth)  # the twist wraps to (-180, 180]
        assert earth.heading_and_tilt_deg(back, truth, convention)[0] == pytest.approx(-179.0, abs=1e-9)
        side = np.cross(up, [1.0, 0.0, 0.0])
        side /= np.linalg.norm(side)
        tilted = rot.multiply(rot.from_rotvec(np.radians(1.5) * side), truth)  # 1.5 deg about a horizontal axis: tilt only
        heading, tilt = earth.heading_and_tilt_deg(tilted, truth, convention)
        assert tilt == pytest.approx(1.5, abs=1e-9) and abs(heading) < 1e-9


def test_earth_frame_names_change_convention_and_an_attitude_follows_its_earth_frame():
    assert earth.renamed("wb3ekf_nwu", "enu") == "wb3ekf_enu" and earth.renamed("ned", "nwu") == "nwu"
    assert earth.renamed("a_b_NED", "enu") == "a_b_enu" and earth.convention_of("a_b_NED") == "ned"
    assert earth.convention_of("vicon_world") is None and earth.convention_of("enu") == "enu"
    with pytest.raises(ImubenchError, match="the earth frame 'vicon_world' names no convention"):
        earth.renamed("vicon_world", "enu")
    with pytest.raises(ImubenchError, match="unknown earth frame convention 'xyz'"):
        earth.renamed("imu_ned", "xyz")
    rng = np.random.default_rng(15)
    q = rot.random(6, rng)
    cov = np.tile(np.diag([1e-4, 2e-4, 3e-4]), (6, 1, 1))
    att = AttitudeSeries(np.arange(6) * 0.1, q, "vqf_nwu", "imu", source="a.csv", clock="c", masks={"m": np.arange(6) > 2},
                         cov_rad2=cov)
    enu = att.in_convention("enu")
    assert enu.parent == "vqf_enu" and enu.child == "imu" and (enu.source, enu.clock) == ("a.csv", "c")
    # the same sensor attitude in ENU coordinates: q_enu_nwu q_nwu_imu, a vector in the sensor frame lands on the same
    # physical direction (NWU's x is north, ENU's y)
    v = np.array([0.3, -0.4, 0.5])
    in_nwu, in_enu = rot.rotate(att.q_wxyz, v), rot.rotate(enu.q_wxyz, v)
    np.testing.assert_allclose(in_enu, np.column_stack([-in_nwu[:, 1], in_nwu[:, 0], in_nwu[:, 2]]), atol=1e-12)
    np.testing.assert_array_equal(enu.cov_rad2, att.cov_rad2)  # the child frame's error: kept as it is
    assert enu.masks["m"].tolist() == att.masks["m"].tolist()
    assert att.in_convention("ned", parent="my_ned").parent == "my_ned"
    back = enu.in_convention("nwu")
    assert back.parent == "vqf_nwu"
    np.testing.assert_allclose(np.abs(np.sum(back.q_wxyz * att.q_wxyz, axis=1)), 1.0, atol=1e-12)
