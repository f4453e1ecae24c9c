"""imubench compare: saved results side by side, and its paired test on virtual-lab trials."""

import csv
import json

import numpy as np
import pytest
from conftest import simulated_folder
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from imubench.cli.main import main
from imubench.measures.metrics import paired_block, paired_rms_difference


@pytest.fixture(scope="module")
def lowrot(tmp_path_factory):
    """The virtual lab's 60 s trial: its WB-3 EKF attitude on the true clock and frames (method truth)."""
    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    folder = simulated_folder(tmp_path_factory, "lowrot", 0)
    result = evaluate(load_session(folder, raw=True, only=["wb3"]), method="truth", estimator="wb3")
    return folder, result.devices["wb3"].samples


def _total_deg(q_ref, q_dev):
    return np.degrees((Rotation.from_quat(q_ref, scalar_first=True).inv() * Rotation.from_quat(q_dev, scalar_first=True)).magnitude())


def test_an_estimator_against_itself_plus_zero_mean_noise_is_no_difference(lowrot):
    """The same attitudes turned by white noise of zero mean (0.05 deg about random axes) score within the margin."""
    _, s = lowrot
    rng = np.random.default_rng(5)
    noise = Rotation.from_rotvec(rng.normal(0.0, np.radians(0.05), (len(s.t_s), 3)))
    noisy = (Rotation.from_quat(s.q_dev_wxyz, scalar_first=True) * noise).as_quat(scalar_first=True)
    a, b = _total_deg(s.q_ref_wxyz, s.q_dev_wxyz), _total_deg(s.q_ref_wxyz, noisy)
    d = paired_rms_difference(a, b, block=paired_block(s.t_s))
    assert d.verdict == "no difference", d
    assert d.ci_deg[0] <= d.difference_deg <= d.ci_deg[1]


def test_an_estimator_better_by_a_fifth_of_a_degree_is_named(lowrot):
    """B is A turned by a constant rotation that makes its RMS error 0.2 deg larger on the 60 s trial: A is better,
    and the interval holds 0.2; swapped, B is."""
    _, s = lowrot
    a = _total_deg(s.q_ref_wxyz, s.q_dev_wxyz)
    rms_a = float(np.sqrt(np.mean(a**2)))
    dev = Rotation.from_quat(s.q_dev_wxyz, scalar_first=True)

    def worse(angle):
        return _total_deg(s.q_ref_wxyz, (dev * Rotation.from_rotvec([angle, 0.0, 0.0])).as_quat(scalar_first=True))

    angle = brentq(lambda x: float(np.sqrt(np.mean(worse(x) ** 2))) - rms_a - 0.2, 0.0, 0.2)
    b = worse(angle)
    d = paired_rms_difference(a, b, block=paired_block(s.t_s))
    assert d.verdict == "A better" and d.difference_deg == pytest.approx(0.2, abs=1e-9)
    assert d.ci_deg[0] < 0.2 < d.ci_deg[1] and d.ci_deg[0] > 0
    assert paired_rms_difference(b, a, block=paired_block(s.t_s)).verdict == "B better"


def test_compare_reads_scores_and_their_samples_and_writes_its_tables(tmp_path_factory, tmp_path):
    """Two estimators' scores of one folder, with their samples files: one table per recording and kind, the paired
    test against the first run, the statistics equal to the score JSONs', CSV, LaTeX, JSON and a figure."""
    folder = simulated_folder(tmp_path_factory, "B", 0)
    for name in ("wb3", "vqf9d"):
        assert main(["-q", "score", str(folder), "--only", "wb3", "--filter", name, "--method", "fast",
                     "--json", str(tmp_path / f"{name}.json"), "--samples", str(tmp_path / f"{name}.csv")]) == 0
    out = tmp_path / "cmp"
    assert main(["-q", "compare", f"EKF={tmp_path / 'wb3.json'}", f"VQF={tmp_path / 'vqf9d.json'}", "--out", str(out)]) == 0
    doc = json.loads((out / "compare.json").read_text())
    (rec,) = doc["recordings"]
    assert rec["recording"] == "B/vicon.csv"
    rows = {(r["label"], r["kind"]): r for r in rec["rows"]}
    assert set(rows) == {("EKF", "fitted"), ("VQF", "fitted"), ("EKF", "absolute"), ("VQF", "absolute")}
    for label, name in (("EKF", "wb3"), ("VQF", "vqf9d")):
        score = json.loads((tmp_path / f"{name}.json").read_text())["devices"]["wb3"]
        assert rows[label, "fitted"]["stats_deg"] == score["stats_deg"]["total"]
        assert rows[label, "absolute"]["stats_deg"] == score["absolute"]["stats_deg"]["total"]
        for kind, part in (("fitted", score), ("absolute", score["absolute"])):  # BROAD's split beside the total
            assert (rows[label, kind]["heading_rmse_deg"], rows[label, kind]["inclination_rmse_deg"]) == (
                part["heading_rmse_deg"], part["inclination_rmse_deg"])
    test = rows["VQF", "fitted"]["test"]
    lo, hi = test["ci_deg"]  # the verdict follows from the interval of RMS(VQF) - RMS(EKF), naming the run it favours
    expected = ("no difference" if -test["margin_deg"] < lo and hi < test["margin_deg"] else "EKF better" if lo > 0
                else "VQF better" if hi < 0 else "undecided")
    assert test["baseline"] == "EKF" and test["verdict"] == expected
    assert test["difference_deg"] == pytest.approx(rows["VQF", "fitted"]["stats_deg"]["rmse"] - rows["EKF", "fitted"]["stats_deg"]["rmse"],
                                                   abs=1e-6)  # the samples file keeps 9 digits
    assert rows["EKF", "absolute"]["test"] is None  # the first absolute run: the baseline of its kind
    # the samples file holds the absolute score's errors beside the fitted one's: the absolute runs are tested too
    absolute = rows["VQF", "absolute"]["test"]
    assert absolute["baseline"] == "EKF" and absolute["difference_deg"] == pytest.approx(
        rows["VQF", "absolute"]["stats_deg"]["rmse"] - rows["EKF", "absolute"]["stats_deg"]["rmse"], abs=1e-6)
    table = list(csv.DictReader((out / "compare.csv").open()))
    assert len(table) == 4 and {r["scoring"] for r in table} == {"fitted (fast)", "absolute (physics)"}
    assert float(table[0]["heading_rmse"]) == pytest.approx(rows[table[0]["label"], "fitted"]["heading_rmse_deg"], rel=1e-12)
    assert "\\begin{tabular}" in (out / "compare.tex").read_text()
    md = (out / "compare.md").read_text()
    assert "## B/vicon.csv: fitted" in md and "## B/vicon.csv: absolute" in md and "| rmse | heading | inclination | mean |" in md
    ekf = rows["EKF", "fitted"]
    assert (f"| EKF | wb3 | fitted (fast) | {ekf['stats_deg']['rmse']:.3f} | {ekf['heading_rmse_deg']:.3f} | "
            f"{ekf['inclination_rmse_deg']:.3f} | {ekf['stats_deg']['mean']:.3f} |") in md
    assert (out / "figures" / "B_vicon.csv.png").stat().st_size > 20_000
    assert main(["-q", "compare", str(tmp_path / "wb3.json"), "--out", str(out)]) == 2  # not replaced without --force


def test_compare_reads_a_batch_folder_with_its_failures(tmp_path):
    """A batch folder's rows: the RMS of each job, a failed job as a row with its reason."""
    out = tmp_path / "grid"
    out.mkdir()
    (out / "results.csv").write_text(
        "job,trial,seed,estimator,params,method,total_rmse_deg,heading_rmse_deg,inclination_rmse_deg,error,recording,device\n"
        "a,D,0,wb3,{},fast,0.41,0.3,0.2,,,wb3\n"
        "b,D,0,vqf9d,{},fast,,,,alignment failed: gyro_residual,,wb3\n")
    assert main(["-q", "compare", str(out), "--out", str(tmp_path / "c")]) == 0
    rows = json.loads((tmp_path / "c" / "compare.json").read_text())["recordings"][0]["rows"]
    assert rows[0]["stats_deg"] == {"rmse": 0.41} and rows[0]["status"] == "ok"
    assert (rows[0]["heading_rmse_deg"], rows[0]["inclination_rmse_deg"]) == (0.3, 0.2) and rows[1]["heading_rmse_deg"] is None
    assert rows[1]["status"] == "failed: alignment failed: gyro_residual"


@pytest.mark.parametrize(("files", "message"), [
    ({"x.json": '{"a": 1}'}, "expected a score JSON"),
    ({"x.txt": "hello"}, "expected a score JSON, a samples file"),
    ({"x.csv": "device,t_s\nimu,0.0\n"}, "missing ['scored', 'total_err_deg']"),
])
def test_compare_refuses_what_is_not_a_result(tmp_path, capsys, files, message):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    assert main(["-q", "compare", *(str(tmp_path / n) for n in files)]) == 2
    err = capsys.readouterr().err
    assert message in err and next(iter(files)) in err


def test_the_paired_interval_covers_a_known_difference_at_its_level():
    """Two runs whose errors are correlated in time (stationary AR(1), correlation times of 10 and 50 samples in 3000,
    with a part both share) and differ in RMS by a known amount: the paired interval, with compare's block (a tenth
    of the samples), holds the true difference in 91-99 % of 200 seeded recordings (bench/results/known_answers.md
    measures it on more); with blocks of single samples it would not (under 60 % of 20)."""
    from imubench.measures.known_answers import paired_interval

    for tau in (10, 50):
        assert 0.91 <= paired_interval(200, tau).fraction <= 0.99, tau
        assert paired_interval(20, tau, single_samples=True, n_boot=200).fraction < 0.6, tau


@pytest.mark.parametrize("worse", ["first", "second"])
def test_the_paired_verdict_names_the_run_with_the_smaller_error(worse):
    """Two runs of one recording whose errors differ by 0.3 deg on every sample: the verdict names the better one by its
    label, whichever is the baseline."""
    from imubench.report.compare import Run, compare

    t = np.arange(0.0, 60.0, 0.01)
    small, large = 1.0 + 0.1 * np.sin(t), 1.3 + 0.1 * np.sin(t)
    errors = {"first": large if worse == "first" else small, "second": small if worse == "first" else large}
    stats = {"rmse": 1.0}
    runs = [Run(label, "rec", "rec", "dev", "fast", "fitted", "ok", stats, {}, None, t_s=t, errors_deg=e, source=f"{label}.json")
            for label, e in errors.items()]
    (rec,) = compare(runs)["recordings"]
    test = rec["rows"][1]["test"]
    assert test["baseline"] == "first"
    assert test["verdict"] == ("second better" if worse == "first" else "first better")
    assert test["difference_deg"] == pytest.approx(-0.3 if worse == "first" else 0.3, abs=1e-3)
