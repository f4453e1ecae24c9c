"""ROS bags, TUM trajectories and EuRoC folders score to the numbers of the formats they were written from (issue 16)."""

import dataclasses

import numpy as np
import pytest
from conftest import BROAD_02
from formats_data import write_bag, write_euroc

from imubench import io
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.pipeline.evaluation import evaluate
from imubench.pipeline.loading import load_session


@pytest.fixture(scope="module")
def broad():
    rec = io.read(BROAD_02)
    return rec.pick(ImuSeries, "imu"), rec.pick(AttitudeSeries, "optical")


@pytest.fixture(scope="module")
def hdf5_scores():
    session = load_session(reference=f"{BROAD_02}#optical", devices=[("imu", f"{BROAD_02}#imu")], raw=True)
    return evaluate(session, method="none", estimator="vqf9d").devices["imu"].errors


def _close(a, b, tol=1e-6):
    for field in ("rms_roll_deg", "rms_pitch_deg", "rms_yaw_deg", "total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"):
        assert abs(getattr(a, field) - getattr(b, field)) < tol, (field, getattr(a, field), getattr(b, field))
    assert a.n_samples == b.n_samples


@pytest.mark.parametrize("version", ["ros2", "ros1"])
def test_a_bag_of_a_broad_trial_scores_as_the_hdf5_file(broad, hdf5_scores, tmp_path, version):
    imu, optical = broad
    if version == "ros1":  # the whole trial as a ROS 2 bag; its first 30 s as a ROS 1 bag (the same reader)
        from imubench.pipeline.evaluation import Session

        imu = imu.window(0, int(np.searchsorted(imu.t_s, 30.0)))
        optical = optical.subset(optical.t_s <= 30.0)
        hdf5_scores = evaluate(Session(optical, {"imu": imu}), method="none", estimator="vqf9d").devices["imu"].errors
    bag = tmp_path / ("broad.bag" if version == "ros1" else "broad_bag")
    write_bag(imu, bag, poses=optical, pose_frame=optical.parent)
    assert io.detect(bag).name == "ros-bag"
    rec = io.read(bag)
    assert set(rec.streams) == {"/imu", "/optical"}
    got = rec.pick(ImuSeries, "/imu")
    np.testing.assert_allclose(got.t_s, imu.t_s, rtol=0, atol=1e-9)  # header stamps, to the nanosecond
    np.testing.assert_array_equal(got.gyr_rad_s, imu.gyr_rad_s)
    np.testing.assert_allclose(got.mag_uT, imu.mag_uT, rtol=1e-15)
    session = load_session(reference=f"{bag}#/optical", devices=[("imu", f"{bag}#/imu")], raw=True)
    _close(evaluate(session, method="none", estimator="vqf9d").devices["imu"].errors, hdf5_scores)


def test_a_tum_file_of_the_reference_scores_as_the_hdf5_file(broad, hdf5_scores, tmp_path):
    _, optical = broad
    path = tmp_path / "optical.tum"
    io.write(optical, path, format="tum")
    assert io.detect(path).name == "tum"
    session = load_session(reference=str(path), devices=[("imu", f"{BROAD_02}#imu")], raw=True)
    _close(evaluate(session, method="none", estimator="vqf9d").devices["imu"].errors, hdf5_scores)


def test_tum_lines_and_frames(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text("# parent_frame: enu\n# child_frame: body\n0.0 1 2 3 0 0 0 1\n0.01 1 2 3 0 0 0.0998334 0.9950042\n")
    s = io.read(path).pick(AttitudeSeries)
    assert (s.parent, s.child) == ("enu", "body")
    np.testing.assert_allclose(s.q_wxyz[1], [0.9950042, 0, 0, 0.0998334], atol=1e-6)  # x y z w in the file
    path.write_text("0.0 1 2 3 0 0 0 1\n0.01 1 2 3 0 0 0\n")
    with pytest.raises(ImubenchError, match="expected 8 values") as err:
        io.read(path, format="tum")
    assert err.value.line == 2


def test_a_euroc_folder(tmp_path, broad):
    imu, _ = broad
    short = imu.window(0, 500)
    written = write_euroc(dataclasses.replace(short, mag_uT=None), tmp_path / "MH_01")
    rec = io.read(tmp_path / "MH_01")
    got = rec.pick(ImuSeries, "imu0")
    np.testing.assert_allclose(got.t_s, written.t_s, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got.acc_m_s2, short.acc_m_s2)
    gt = tmp_path / "MH_01" / "mav0" / "state_groundtruth_estimate0"
    gt.mkdir()
    gt.joinpath("data.csv").write_text("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
                                       "1403636579758555392,4.68,-1.78,0.79,0.5,-0.5,0.5,-0.5\n"
                                       "1403636579763555584,4.68,-1.78,0.79,0.5,-0.5,0.5,-0.5\n")
    pose = io.read(tmp_path / "MH_01").pick(AttitudeSeries, "state_groundtruth_estimate0")
    assert pose.t_s[0] == pytest.approx(1403636579.758555392, abs=1e-6)
    np.testing.assert_allclose(pose.q_wxyz[0], [0.5, -0.5, 0.5, -0.5])
    with pytest.raises(ImubenchError, match="EuRoC"):
        io.read(tmp_path / "MH_01" / "mav0" / "imu0") if False else io.read(tmp_path)  # a plain folder is neither


@pytest.mark.parametrize("version", ["ros2", "ros1"])
def test_a_bag_read_in_bulk_is_the_bag_read_message_by_message(broad, tmp_path, version):
    """The bulk read (fixed byte offsets found in the first message, checked against rosbags on five) gives the same
    arrays, bit for bit, as deserialising every message with rosbags; so does a bag whose layout it cannot use."""
    from unittest import mock

    from imubench.io import rosbag

    imu, optical = broad
    imu = imu.window(0, int(np.searchsorted(imu.t_s, 20.0)))
    optical = optical.subset(optical.t_s <= 20.0)
    bag = tmp_path / ("b.bag" if version == "ros1" else "b_bag")
    write_bag(imu, bag, poses=optical, pose_frame=optical.parent)
    calls = []
    real = rosbag._bulk

    def spy(*args):
        calls.append(out := real(*args))
        return out

    with mock.patch.object(rosbag, "_bulk", spy):
        fast = rosbag.read(bag)
    assert len(calls) == 3 and all(c is not None for c in calls)  # imu, mag and poses, each in bulk
    with mock.patch.object(rosbag, "_bulk", lambda *a: None):
        slow = rosbag.read(bag)
    assert set(fast.streams) == set(slow.streams)
    for name, a in fast.streams.items():
        b = slow.streams[name]
        for field in ("t_s", "q_wxyz", "gyr_rad_s", "acc_m_s2", "mag_uT"):
            if getattr(a, field, None) is not None:
                np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_euroc_folder_of_poses_only_its_errors_and_a_file_cut_short(tmp_path, broad):
    """A folder with only a pose sensor is EuRoC's too, a plain one is not; a short row and a bad cell are refused naming
    the file, the line and what was expected; a data.csv cut inside its last line loses that line, and says so."""
    from imubench.io import euroc

    poses = tmp_path / "V1" / "mav0" / "vicon0"
    poses.mkdir(parents=True)
    header = "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
    rows = ["1403636579758555392,4.68,-1.78,0.79,1,0,0,0", "1403636579763555584,4.68,-1.78,0.79,1,0,0,0"]
    poses.joinpath("data.csv").write_text(header + "\n".join(rows) + "\n")
    assert io.detect(tmp_path / "V1").name == "euroc" and set(io.read(tmp_path / "V1").streams) == {"vicon0"}
    (tmp_path / "plain" / "mav0").mkdir(parents=True)
    assert euroc.root_of(tmp_path / "plain") is None
    with pytest.raises(ImubenchError, match="not a EuRoC/ASL folder"):
        euroc.read(tmp_path / "plain")
    poses.joinpath("data.csv").write_text(header + rows[0] + "\n1403636579763555584,4.68,-1.78\n")
    with pytest.raises(ImubenchError, match=r"vicon0/data.csv: line 3: expected at least 8 comma-separated values, got 3"):
        io.read(tmp_path / "V1")
    poses.joinpath("data.csv").write_text(header + rows[0] + "\n" + rows[1].replace("4.68", "x") + "\n")
    with pytest.raises(ImubenchError, match=r"vicon0/data.csv: line 3: column '1': expected a number, got 'x'"):
        io.read(tmp_path / "V1")
    imu, _ = broad
    write_euroc(dataclasses.replace(imu.window(0, 50), mag_uT=None), tmp_path / "MH")
    data = tmp_path / "MH" / "mav0" / "imu0" / "data.csv"
    text = data.read_text()
    data.write_text(text[: len(text) - 12])  # the last row cut inside a number
    rec = io.read(tmp_path / "MH")
    n_rows = sum(1 for line in text.splitlines() if line and not line.startswith("#"))
    assert len(rec.streams["imu0"].t_s) == n_rows - 1
    (finding,) = rec.metadata["findings"]
    assert finding["check"] == "truncated" and finding["streams"] == ["imu0"]
