"""RepoIMU trials: read as the dataset writes them, scored as the same streams in the project's own formats are, and a
folder of them scored in one command."""

import csv
import json

import numpy as np
import pytest
from conftest import BROAD_02

from imubench import io
from imubench.cli.main import main
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, Recording
from imubench.io import repoimu

HEADER = ("Time (s);Vicon Orientation;;;;IMU Acceleration;;;IMU Gyroscope;;;IMU Magnetometer;;;\n"
          ";W;X;Y;Z;X;Y;Z;X;Y;Z;X;Y;Z;\n")
ROW = "0.01;1;-0.00013107;9.5441e-005;6.4336e-005;-0.018884;0.21893;9.8004;0.007174;-0.008873;0.005772;-0.16554;0.35674;-0.88974"


def _stretch(seconds=60.0):
    """BROAD 02's raw IMU and optical attitude over ``seconds`` of their longest gap-free stretch, on the same stamps."""
    rec = io.read(BROAD_02)
    imu, opt = rec.streams["imu"], rec.streams["optical"]
    keep = np.isin(imu.t_s, opt.t_s).astype(int)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], keep, [0]])))  # starts and ends of the runs of optical samples
    starts, ends = edges[::2], edges[1::2]
    k = int(np.argmax(ends - starts))
    sel = np.arange(starts[k], min(ends[k], starts[k] + int(seconds / 0.0035)))
    t = imu.t_s[sel]
    q = opt.q_wxyz[np.searchsorted(opt.t_s, t)]
    return (ImuSeries(t, imu.gyr_rad_s[sel], imu.acc_m_s2[sel], imu.mag_uT[sel], frame="repoimu_imu"),
            AttitudeSeries(t, q, "repoimu_world", "repoimu_stick"))


def test_a_trial_as_the_dataset_writes_it_is_read_with_its_units_and_frames(tmp_path):
    p = tmp_path / "TStick_Test02_Trial2.csv"
    p.write_text(HEADER + ROW + "\n" + ROW.replace("0.01;", "0.02;", 1) + "\n")
    assert io.detect(p).name == "repoimu"
    rec = io.read(p)
    vicon, imu = rec.streams["vicon"], rec.streams["imu"]
    np.testing.assert_allclose(vicon.q_wxyz[0], np.array([1, -0.00013107, 9.5441e-5, 6.4336e-5]) / np.linalg.norm([1, -0.00013107, 9.5441e-5, 6.4336e-5]))
    np.testing.assert_array_equal(imu.acc_m_s2[0], [-0.018884, 0.21893, 9.8004])
    np.testing.assert_array_equal(imu.gyr_rad_s[0], [0.007174, -0.008873, 0.005772])
    assert imu.mag_units == "nominal" and vicon.clock == imu.clock == "repoimu" and list(vicon.t_s) == [0.01, 0.02]
    assert "Szczesna" in rec.metadata["attribution"]


@pytest.mark.parametrize("body, message", [
    (HEADER.replace(";W;", ";Q;"), "line 2: expected RepoIMU's second header row"),
    (HEADER, "expected at least one data row"),
    (HEADER + ROW + "\n" + ROW.replace("0.01;", "0.02;", 1)[:-9] + "\n", "line 4: expected 14 semicolon-separated values"),
    (HEADER + ROW + "\n" + ROW.replace("0.01;1;", "0.02;x;", 1) + "\n", "line 4: column 'vicon_w': expected a number, got 'x'"),
    (HEADER + ROW + "\n" + ROW + "\n" + ROW.replace("0.01;", "0.005;", 1) + "\n", "line 5: expected strictly increasing timestamps"),
])
def test_a_damaged_trial_is_refused_naming_its_line(tmp_path, body, message):
    p = tmp_path / "t.csv"
    p.write_text(body)
    with pytest.raises(ImubenchError, match=message):
        repoimu.read(p)


def test_a_stamp_given_twice_is_dropped_with_a_finding(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text(HEADER + ROW + "\n" + ROW + "\n" + ROW.replace("0.01;", "0.02;", 1) + "\n")
    rec = repoimu.read(p)
    assert len(rec.streams["imu"].t_s) == 2 and any("twice" in f["message"] or "duplicate" in f["check"] for f in rec.metadata["findings"])


def test_a_trial_scores_as_the_same_streams_in_imu_csv_and_attitude_csv(tmp_path):
    """BROAD 02's first gap-free minute written as a RepoIMU trial and as an IMU CSV plus an attitude CSV: VQF 9D scored
    by the fast method gives the same total RMSE and alignment both ways (the magnetometer in arbitrary units both ways)."""
    imu, vicon = _stretch()
    trial = tmp_path / "trial.csv"
    repoimu.write(Recording({"vicon": vicon, "imu": imu}), trial)
    io.write(imu, tmp_path / "imu.csv")
    io.write(vicon, tmp_path / "ref.csv")
    common = ["--filter", "vqf9d", "--method", "fast"]
    assert main(["-q", "score", "--reference", f"{trial}#vicon", "--device", f"imu={trial}#imu", *common, "--json", str(tmp_path / "a.json")]) == 0
    assert main(["-q", "score", "--reference", str(tmp_path / "ref.csv"), "--device", f"imu={tmp_path / 'imu.csv'}", "--mag-units",
                 "arbitrary", *common, "--json", str(tmp_path / "b.json")]) == 0
    a, b = (json.loads((tmp_path / f"{k}.json").read_text())["devices"]["imu"] for k in "ab")
    assert a["total_rmse_deg"] == pytest.approx(b["total_rmse_deg"], abs=1e-9) and a["total_rmse_deg"] < 5.0
    assert a["alignment"]["q_body_wxyz"] == pytest.approx(b["alignment"]["q_body_wxyz"], abs=1e-9)


def test_a_datasets_folder_is_scored_in_one_command_and_compared_across_its_recordings(tmp_path, capsys):
    """A folder of two RepoIMU trials (BROAD 02's gap-free stretch, its halves), a file of another format and a note:
    `imubench batch --dataset` scores the two trials with VQF 9D, and `imubench compare` ranks them across both."""
    from imubench.experiments.batch import dataset_recordings

    imu, vicon = _stretch(100.0)
    half = len(imu.t_s) // 2
    data = tmp_path / "repoimu"
    data.mkdir()
    for k, sel in enumerate((slice(None, half), slice(half, None))):
        part = Recording({"vicon": AttitudeSeries(vicon.t_s[sel], vicon.q_wxyz[sel], vicon.parent, vicon.child),
                          "imu": ImuSeries(imu.t_s[sel], imu.gyr_rad_s[sel], imu.acc_m_s2[sel], imu.mag_uT[sel], frame=imu.frame)})
        repoimu.write(part, data / f"TStick_Test0{k + 1}_Trial1.csv")
    io.write(vicon, data / "attitude.csv")  # one kind of stream: not a dataset file
    (data / "notes.txt").write_text("the stick was taped\n")
    assert [p.rsplit("/", 1)[-1] for p in dataset_recordings(data)] == ["TStick_Test01_Trial1.csv", "TStick_Test02_Trial1.csv"]
    out = tmp_path / "out"
    assert main(["-q", "batch", "--dataset", str(data), "--filter", "vqf9d", "--method", "fast", "--workers", "1", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 2 and all(r["error"] == "" and float(r["total_rmse_deg"]) < 5.0 for r in rows)
    assert main(["compare", str(out)]) == 0
    assert "## Across 2 recordings: fitted, total RMSE" in capsys.readouterr().out
    with pytest.raises(ImubenchError, match="no recording here"):
        dataset_recordings(tmp_path / "out" / "jobs")
    assert main(["batch", "--dataset", str(data), "--out", str(tmp_path / "x")]) == 2  # no estimator named
    assert "name the estimators" in capsys.readouterr().err
    assert main(["batch", "--out", str(tmp_path / "x")]) == 2
    assert main(["batch", str(tmp_path / "grid.toml"), "--filter", "vqf9d"]) == 2
