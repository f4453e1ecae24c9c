import json
import subprocess
import sys

import h5py
import numpy as np
import pytest
from conftest import BROAD_02, documented
from formats_data import markers

from imubench import io
from imubench.cli.main import main
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries


def broad_reference_rmse(q_imu, q_opt, movement):
    """BROAD's own definitions (broad_utils.py), written out independently of imubench."""
    def mult(a, b):
        w1, x1, y1, z1 = a.T
        w2, x2, y2, z2 = b.T
        return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=1)
    e = mult(q_imu / np.linalg.norm(q_imu, axis=1)[:, None], q_opt * [1, -1, -1, -1])
    e = e / np.linalg.norm(e, axis=1)[:, None]
    total = 2 * np.arccos(np.clip(np.abs(e[:, 0]), 0, 1))
    heading = 2 * np.arctan(np.abs(e[:, 3] / e[:, 0]))
    incl = 2 * np.arccos(np.clip(np.sqrt(e[:, 0] ** 2 + e[:, 3] ** 2), 0, 1))
    rmse = lambda v: np.degrees(np.sqrt(np.nanmean(v[movement] ** 2)))  # noqa: E731
    return rmse(total), rmse(heading), rmse(incl)


def write_csv(path, t, q, extra=None):
    with open(path, "w") as fh:
        fh.write("t_s,qw,qx,qy,qz" + ("," + ",".join(extra) if extra else "") + "\n")
        for k in range(len(t)):
            cells = ["" if np.isnan(v) else repr(float(v)) for v in q[k]]
            tail = [str(int(extra[name][k])) for name in extra] if extra else []
            fh.write(",".join([repr(float(t[k])), *cells, *tail]) + "\n")


def test_score_reproduces_broad_metric_on_generic_csvs(tmp_path):
    from vqf import VQF

    with h5py.File(BROAD_02) as f:
        rate = float(f.attrs["sampling_rate"])
        gyr, acc, mag = (np.ascontiguousarray(f[k][()]) for k in ("imu_gyr", "imu_acc", "imu_mag"))
        q_opt, movement = f["opt_quat"][()], f["movement"][()].astype(bool)
    q_imu = VQF(1 / rate).updateBatch(gyr, acc, mag)["quat9D"]
    t = np.arange(len(gyr)) / rate
    write_csv(tmp_path / "ref.csv", t, q_opt, {"movement": movement})
    write_csv(tmp_path / "vqf.csv", t, q_imu)
    out = tmp_path / "score.json"
    code = main(["--quiet", "score", "--reference", str(tmp_path / "ref.csv"), "--device", f"vqf={tmp_path / 'vqf.csv'}",
                 "--align", "none", "--mask", "movement", "--json", str(out)])
    assert code == 0
    res = json.loads(out.read_text())
    dev = res["devices"]["vqf"]
    total, heading, incl = broad_reference_rmse(q_imu, q_opt, movement)
    assert abs(dev["total_rmse_deg"] - total) < 1e-3
    assert abs(dev["heading_rmse_deg"] - heading) < 1e-3
    assert abs(dev["inclination_rmse_deg"] - incl) < 1e-3
    assert 1.3 < total < 1.5  # VQF 9D on trial 02: about 1.38 deg
    for k, value in enumerate((dev["total_rmse_deg"], total)):  # the README's figures: ours, then the dataset's formulas
        quoted, half_digit = documented("docs/results.md", r"own formulas\) \| " + (r"([\d.]+) vs [\d.]+ deg" if k == 0 else r"[\d.]+ vs ([\d.]+) deg"))
        assert abs(value - quoted) <= half_digit, f"README.md says {quoted} deg, the run gives {value:.7f}"
    assert dev["n_samples"] == int((movement & ~np.isnan(q_opt).any(axis=1)).sum())
    assert res["schema_version"] == 1 and set(dev["rms_deg"]) == {"roll", "pitch", "yaw"}


def test_estimate_then_score_the_shipped_broad_trial(tmp_path):
    att = tmp_path / "vqf.csv"
    assert main(["-q", "estimate", str(BROAD_02), "--filter", "vqf9d", "--out", str(att)]) == 0
    out = tmp_path / "s.json"
    assert main(["-q", "score", "--reference", f"{BROAD_02}#optical", "--device", f"vqf={att}", "--align", "none",
                 "--mask", "movement", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert 1.3 < res["devices"]["vqf"]["total_rmse_deg"] < 1.5
    assert "CC BY 4.0" in res["data_attribution"][0]
    # the result file is not overwritten without --force
    assert main(["-q", "score", "--reference", f"{BROAD_02}#optical", "--device", f"vqf={att}", "--align", "none",
                 "--json", str(out)]) == 2


def test_score_markers_reference_and_time_mask(tmp_path):
    io.write(markers(), tmp_path / "vicon.csv", format="vicon-csv")
    from imubench.core.markers import fit_attitude

    truth = fit_attitude(io.read(tmp_path / "vicon.csv").pick(MarkerSeries))
    err = rot.from_rotvec([[0, 0, np.radians(2.0)]])
    dev = AttitudeSeries(truth.t_s, rot.multiply(err, truth.q_wxyz), "vicon_world", "lframe")
    io.write(dev, tmp_path / "dev.csv")
    out = tmp_path / "s.json"
    assert main(["-q", "score", "--reference", str(tmp_path / "vicon.csv"), "--device", f"d={tmp_path / 'dev.csv'}",
                 "--align", "none", "--mask", "0.05:0.3", "--json", str(out)]) == 0
    d = json.loads(out.read_text())["devices"]["d"]
    assert d["heading_rmse_deg"] == pytest.approx(2.0, abs=1e-9)
    assert d["inclination_rmse_deg"] == pytest.approx(0.0, abs=1e-9)
    assert d["n_samples"] == int(((truth.t_s >= 0.05) & (truth.t_s <= 0.3)).sum())


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,zz,0\n")
    proc = subprocess.run([sys.executable, "-m", "imubench", "score", "--reference", str(bad), "--device", f"x={bad}",
                           "--align", "none"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"imubench: error: {bad}: line 3: column 'qy': expected a number, got 'zz'"


def test_no_overlap_is_a_clear_error(tmp_path, capsys):
    a = AttitudeSeries([0.0, 1.0], [[1.0, 0, 0, 0]] * 2, "w", "b")
    b = AttitudeSeries([10.0, 11.0], [[1.0, 0, 0, 0]] * 2, "w", "b")
    io.write(a, tmp_path / "a.csv")
    io.write(b, tmp_path / "b.csv")
    assert main(["score", "--reference", str(tmp_path / "a.csv"), "--device", f"b={tmp_path / 'b.csv'}", "--align", "none"]) == 2
    err = capsys.readouterr().err
    assert "do not overlap" in err and "b.csv" in err and err.count("\n") == 1


def test_raw_imu_as_device_points_to_estimate(tmp_path, capsys):
    from formats_data import imu

    io.write(imu(), tmp_path / "imu.csv")
    assert main(["score", "--reference", f"{BROAD_02}#optical", "--device", f"x={tmp_path / 'imu.csv'}", "--align", "none"]) == 2
    assert "imubench estimate" in capsys.readouterr().err


def test_help_lists_commands():
    proc = subprocess.run([sys.executable, "-m", "imubench", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "score" in proc.stdout and "estimate" in proc.stdout


def test_estimate_params_reach_the_filter(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["-q", "estimate", str(BROAD_02), "--filter", "vqf6d", "--out", str(a)]) == 0
    assert main(["-q", "estimate", str(BROAD_02), "--filter", "vqf6d", "--param", "tauAcc=0.5", "--out", str(b)]) == 0
    qa, qb = io.read(a).pick(AttitudeSeries).q_wxyz, io.read(b).pick(AttitudeSeries).q_wxyz
    assert np.degrees(rot.angle_between(qa, qb)).max() > 0.1
    assert main(["-q", "estimate", str(BROAD_02), "--filter", "nosuch", "--out", str(tmp_path / "c.csv")]) == 2


def test_estimate_wb3_on_a_simulated_raw_imu_file_keeps_the_timestamps(tmp_path):
    sim = tmp_path / "sim"
    assert main(["-q", "simulate", "D", "--out", str(sim), "--seed", "1"]) == 0
    raw = io.read(sim / "wb3.can.csv").pick(ImuSeries)
    out_a, out_b = tmp_path / "wb3.csv", tmp_path / "wb3_fixed.csv"
    assert main(["-q", "estimate", str(sim / "wb3.can.csv"), "--filter", "wb3", "--out", str(out_a)]) == 0
    assert main(["-q", "estimate", str(sim / "wb3.can.csv"), "--filter", "wb3-fixed", "--param", "acc_var_g2=0.003", "--out", str(out_b)]) == 0
    a, b = io.read(out_a).pick(AttitudeSeries), io.read(out_b).pick(AttitudeSeries)
    np.testing.assert_array_equal(a.t_s, raw.t_s)
    assert a.parent == "wb3ekf_nwu" and a.child == "wb3_sensor" and a.clock == "wb3"
    assert np.degrees(rot.angle_between(a.q_wxyz, b.q_wxyz)).max() > 0.05  # the two variants differ
    assert main(["-q", "estimate", str(sim / "wb3.can.csv"), "--filter", "wb3", "--param", "acc_window=1", "--out", str(tmp_path / "c.csv")]) == 2


def test_a_raw_file_read_by_a_second_process_while_the_filter_is_set_up_gives_the_same_estimate(tmp_path, monkeypatch, capsys):
    """``imubench estimate`` reads a long file in a forked process while ``estimators.warm`` loads the filter's kernels:
    the same bytes as read here, the kernel the warm-up loaded is the one the data run (no second compilation), and a
    bad file's error arrives from the child naming its line."""
    from imubench.estimators import warm
    from imubench.estimators.wb3_kernel import run_batch
    from imubench.io import parallel

    sim = tmp_path / "sim"
    assert main(["-q", "simulate", "D", "--out", str(sim), "--seed", "1"]) == 0
    log = sim / "wb3.can.csv"
    monkeypatch.setattr(parallel, "PARALLEL_BYTES", 10**12)
    assert main(["-q", "estimate", str(log), "--filter", "wb3", "--out", str(tmp_path / "here.csv")]) == 0
    forked = []
    real_in_child = parallel.in_child
    monkeypatch.setattr(parallel, "in_child", lambda job, what: forked.append(what) or real_in_child(job, what=what))
    monkeypatch.setattr(parallel, "can_fork", lambda: True)  # whatever threads other tests left running
    monkeypatch.setattr(parallel, "PARALLEL_BYTES", 0)
    assert main(["-q", "estimate", str(log), "--filter", "wb3", "--out", str(tmp_path / "there.csv")]) == 0
    assert forked == [f"reading {log}"]
    assert (tmp_path / "here.csv").read_bytes() == (tmp_path / "there.csv").read_bytes()
    from imubench.estimators import estimate
    from imubench.estimators.wb3_kernel import compile_ahead

    compile_ahead()  # what the install compiles (build_backend/)
    loaded = set(run_batch.overloads)
    warm("wb3")
    raw = io.read(log).pick(ImuSeries)
    estimate(raw, "wb3")
    estimate(ImuSeries(raw.t_s, raw.gyr_rad_s, raw.acc_m_s2, source="no magnetometer"), "wb3")
    assert loaded and set(run_batch.overloads) == loaded  # the install's, the warm-up's and the data's kernel are one
    lines = log.read_text().splitlines(keepends=True)
    lines[30] = lines[30].replace(",", ";", 1)
    (tmp_path / "bad.can.csv").write_text("".join(lines))
    said = []
    for size in (0, 10**12):
        monkeypatch.setattr(parallel, "PARALLEL_BYTES", size)
        assert main(["estimate", str(tmp_path / "bad.can.csv"), "--filter", "wb3", "--out", str(tmp_path / f"bad{size}.csv")]) == 2
        said.append(capsys.readouterr().err)
    assert len(forked) == 2 and said[0] == said[1] and "bad.can.csv" in said[0] and "line 31" in said[0]
    assert not list(tmp_path.glob("bad*.csv"))[1:]  # nothing written but the bad input


def test_help_texts_print_as_written():
    """argparse formats only the help of arguments: a description's "%%" would print as is."""
    from imubench.cli.main import build_parser

    parser = build_parser()
    for name, sub in parser._subparsers._group_actions[0].choices.items():
        text = sub.format_help()
        assert "%%" not in text, name


def test_an_attitude_csv_carries_a_filters_stated_covariance_into_the_nees(tmp_path):
    """The WB-3 EKF's attitudes written by `estimate` keep its covariance (six cov_* columns): the score of the file states
    the NEES the score of the raw log does (the same covariance, read back exactly), and a file without the columns none."""
    att = tmp_path / "ekf.csv"
    assert main(["-q", "estimate", str(BROAD_02), "--filter", "wb3", "--out", str(att)]) == 0
    assert "cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz" in att.read_text()[:2000]
    common = ["--reference", f"{BROAD_02}#optical", "--align", "none", "--mask", "movement"]
    assert main(["-q", "score", *common, "--device", f"ekf={att}", "--json", str(tmp_path / "a.json")]) == 0
    assert main(["-q", "score", *common, "--device", f"ekf={BROAD_02}#imu", "--filter", "wb3", "--json", str(tmp_path / "b.json")]) == 0
    a, b = (json.loads((tmp_path / f"{k}.json").read_text())["devices"]["ekf"]["consistency"] for k in "ab")
    assert a["mean_nees"] == pytest.approx(b["mean_nees"], rel=1e-9) and a["mean_nees"] > 3.0
    plain = tmp_path / "plain.csv"
    lines = att.read_text().splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("t_s,"))
    plain.write_text("\n".join(lines[:header] + [",".join(c.split(",")[:5]) for c in lines[header:]]) + "\n")
    assert main(["-q", "score", *common, "--device", f"ekf={plain}", "--json", str(tmp_path / "c.json")]) == 0
    assert json.loads((tmp_path / "c.json").read_text())["devices"]["ekf"].get("consistency") is None
    partial = tmp_path / "partial.csv"
    partial.write_text("t_s,qw,qx,qy,qz,cov_xx\n0,1,0,0,0,1e-4\n0.01,1,0,0,0,1e-4\n")
    with pytest.raises(ImubenchError, match="line 1: a covariance has the six columns .*missing cov_xy"):
        io.read(partial)


@pytest.mark.parametrize(("argv", "command"), [
    (["score", "DIR"], "score"), (["-q", "calibrate", "DIR"], "calibrate"), (["--quiet", "-q", "compare"], "compare"),
    (["--help"], None), (["--version"], None), ([], None), (["scor", "DIR"], None), (["-x", "score"], None), (["DIR", "score"], None),
])
def test_a_run_of_one_subcommand_names_it_and_anything_else_builds_every_parser(argv, command):
    from imubench.cli.main import command_of

    assert command_of(argv) == command


def test_a_run_of_one_subcommand_imports_no_other_and_parses_as_the_whole_parser_does():
    """`imubench score ...` builds the score parser alone (the other subcommands' modules cost 0.1 s to import), and it
    reads the arguments exactly as the parser of every subcommand reads them."""
    import subprocess
    import sys

    code = ("import sys; from imubench.cli.main import build_parser, command_of; "
            "argv = ['-q', 'score', 'DIR', '--method', 'fast', '--mask', 'movement']; "
            "one = build_parser(command_of(argv)).parse_args(argv); "
            "print(sorted(m for m in sys.modules if m.startswith('imubench.cli.') and m not in ('imubench.cli.common', 'imubench.cli.main'))); "
            "print(vars(one) == vars(build_parser().parse_args(argv)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.splitlines()
    assert out[0] == "['imubench.cli.score', 'imubench.cli.tables']"
    assert out[1] == "True"
    with pytest.raises(SystemExit):  # a word no subcommand has: the whole parser, whose error lists them
        main(["scor", "DIR"])
