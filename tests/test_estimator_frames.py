"""Every built-in estimator's output is in the earth frame its name declares (a known static attitude)."""

import numpy as np
import pytest

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import ImuSeries
from imubench.estimators import BUILTIN, estimate

FIELD_NWU = np.array([30.0, 0.0, -35.0])


def static_imu(q_nwu_sensor, seconds=20.0, rate_hz=100.0):
    t = np.arange(0, seconds, 1 / rate_hz)
    n = len(t)
    acc = np.tile(rot.rotate(rot.conjugate(q_nwu_sensor), [0.0, 0.0, 9.81]), (n, 1))
    mag = np.tile(rot.rotate(rot.conjugate(q_nwu_sensor), FIELD_NWU), (n, 1))
    return ImuSeries(t, np.zeros((n, 3)), acc, mag, frame="sensor")


@pytest.mark.parametrize("name", sorted(BUILTIN))
@pytest.mark.parametrize("ypr_deg", [(30.0, 10.0, -20.0), (-120.0, -35.0, 150.0)])
def test_estimator_output_is_in_its_declared_frame(name, ypr_deg):
    q_nwu = rot.from_euler_zyx(np.radians(ypr_deg))
    out = estimate(static_imu(q_nwu), name)
    assert out.child == "sensor" and len(out) == 2000
    conv = earth.convention_of(out.parent)
    up_sensor = rot.rotate(rot.conjugate(q_nwu), [0.0, 0.0, 1.0])
    up_earth = {"enu": [0, 0, 1], "nwu": [0, 0, 1], "ned": [0, 0, -1], None: [0, 0, 1]}[conv]
    # inclination: the estimate maps the sensor's up axis onto its earth frame's up axis
    np.testing.assert_allclose(rot.rotate(out.q_wxyz[-1], up_sensor), up_earth, atol=2e-3)
    if conv is None:
        assert "6d" in out.parent  # only a filter without a magnetometer may leave its heading undeclared
        return
    # full attitude: q_conv_sensor = q_conv_nwu q_nwu_sensor (heading 0: north along the world's x)
    q_conv_nwu = rot.multiply(rot.conjugate(earth.q_world_earth(conv, 0.0)), earth.q_world_earth("nwu", 0.0))
    expected = rot.multiply(q_conv_nwu, q_nwu)
    assert np.degrees(rot.angle_between(out.q_wxyz[-1], expected)) < 0.5


def test_baselines_reject_unknown_parameters():
    imu = static_imu(rot.from_euler_zyx([0.0, 0.0, 0.0]), seconds=1.0)
    for name in ("madgwick", "imufusion", "vqf9d", "ic3-euler"):
        with pytest.raises(ImubenchError, match="parameters"):
            estimate(imu, name, not_a_parameter=1.0)


def test_a_user_estimator_registers_through_an_entry_point(tmp_path, monkeypatch):
    from importlib.metadata import EntryPoint

    import imubench.core.registry
    import imubench.estimators as registry

    (tmp_path / "my_filters.py").write_text(
        "from imubench.core.series import AttitudeSeries\n"
        "from imubench.estimators import EstimatorEntry\n"
        "import numpy as np\n"
        "def still(imu, **params):\n"
        "    q = np.tile([1.0, 0.0, 0.0, 0.0], (len(imu), 1))\n"
        "    return AttitudeSeries(imu.t_s, q, parent='mine_enu', child=imu.frame)\n"
        "STILL = EstimatorEntry('still', still, None, 'mine_enu', needs_mag=False)\n"
        "def bare(imu):\n"
        "    return still(imu)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    ep = EntryPoint(name="still", value="my_filters:STILL", group=registry.ENTRY_POINT_GROUP)
    monkeypatch.setattr(imubench.core.registry, "entry_points", lambda group: [ep] if group == registry.ENTRY_POINT_GROUP else [])
    registry.ESTIMATORS.refresh()  # the entry points are read once per process: read them again, now
    assert registry.available()["still"] == "my_filters:STILL"
    out = estimate(static_imu(rot.from_euler_zyx([0.0, 0.0, 0.0]), seconds=1.0), "still")
    assert out.parent == "mine_enu" and len(out) == 100
    with pytest.raises(ImubenchError, match="unknown estimator 'nosuch'.*still"):
        estimate(static_imu(rot.from_euler_zyx([0.0, 0.0, 0.0]), seconds=1.0), "nosuch")
    # a bare function is no entry: the registry says what it needs (the contract), not a failure later
    bare = EntryPoint(name="bare", value="my_filters:bare", group=registry.ENTRY_POINT_GROUP)
    monkeypatch.setattr(imubench.core.registry, "entry_points", lambda group: [bare] if group == registry.ENTRY_POINT_GROUP else [])
    registry.ESTIMATORS.refresh()
    with pytest.raises(ImubenchError, match="must be a EstimatorEntry whose name is 'bare'"):
        estimate(static_imu(rot.from_euler_zyx([0.0, 0.0, 0.0]), seconds=1.0), "bare")
    registry.ESTIMATORS.refresh()  # read on next use, after the monkeypatch is undone: the fake entry point does not stay


def test_every_baselines_parameters_are_a_dataclass_with_the_librarys_defaults():
    """VqfParams is VQF's own table (names and defaults), and a parameter set changes what the filter does."""
    import dataclasses

    from vqf import VQF

    from imubench.estimators.baselines import ImufusionParams, MadgwickParams, MahonyParams, VqfParams

    assert dataclasses.asdict(VqfParams()) == VQF(0.01).params
    for kind in (VqfParams, MadgwickParams, MahonyParams, ImufusionParams):
        assert dataclasses.is_dataclass(kind) and dataclasses.fields(kind)
    imu = static_imu(rot.from_euler_zyx(np.radians([30.0, 10.0, -20.0])), seconds=2.0)
    q0 = estimate(imu, "vqf9d").q_wxyz
    assert np.array_equal(q0, estimate(imu, "vqf9d", tauAcc=3.0).q_wxyz)  # the default, given: the same
    assert not np.allclose(q0, estimate(imu, "vqf9d", tauAcc=0.5).q_wxyz)
    with pytest.raises(ImubenchError, match="parameter values"):
        estimate(imu, "vqf9d", tauAcc="fast")


@pytest.mark.parametrize("convention", earth.CONVENTIONS)
def test_heading_and_tilt_split_a_world_error_as_the_earth_frame_is_built(convention):
    """A q_world turned about the true up by a heading and tipped off it: heading_and_tilt_deg gives each back (signed
    heading, unsigned tilt), in every convention; the field's dip about an up is its inclination."""
    q_true = rot.multiply(rot.from_rotvec([0.01, -0.02, 0.0]), earth.q_world_earth(convention, 0.7))  # a world not level
    up = rot.rotate(q_true, earth.up_in(convention))
    tip = rot.from_rotvec(np.radians(0.8) * np.cross(up, [1.0, 0.0, 0.0]) / np.linalg.norm(np.cross(up, [1.0, 0.0, 0.0])))
    q = rot.multiply(tip, rot.multiply(rot.from_rotvec(np.radians(-2.5) * up), q_true))
    heading, tilt = earth.heading_and_tilt_deg(q, q_true, convention)
    assert heading == pytest.approx(-2.5, abs=1e-9) and tilt == pytest.approx(0.8, abs=1e-9)
    assert earth.dip_deg(earth.field_world_uT(48.0, np.radians(62.0), 0.3), [0.0, 0.0, 1.0]) == pytest.approx(62.0, abs=1e-9)


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_each_estimator_keeps_its_stated_contract(name):
    """Each entry names its parameters' dataclass, its output's parent frame with and without a magnetometer, and
    whether it needs one: what it does on a still second says the same (an IMU without a magnetometer refused before
    it runs where it needs one)."""
    import dataclasses

    from imubench.core.errors import ImubenchError
    from imubench.core.series import ImuSeries
    from imubench.estimators import ESTIMATORS, EstimatorEntry

    entry = ESTIMATORS[name]
    assert isinstance(entry, EstimatorEntry) and entry.name == name and dataclasses.is_dataclass(entry.params)
    n = 300

    def still(mag: bool) -> ImuSeries:
        return ImuSeries(np.arange(n) * 0.01, np.zeros((n, 3)), np.tile([0.0, 0.0, 9.81], (n, 1)),
                         np.tile([20.0, 0.0, -40.0], (n, 1)) if mag else None, frame="still", source="a still second")

    assert estimate(still(True), name).parent == entry.parent_for(True) == entry.parent
    if entry.needs_mag:
        with pytest.raises(ImubenchError, match="needs magnetometer data"):
            estimate(still(False), name)
    else:
        assert estimate(still(False), name).parent == entry.parent_for(False)
