"""Per-sample errors and summary statistics (issue 16): the exported samples are the ones the RMS is over."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import simulated_folder

from imubench.cli.main import main
from imubench.pipeline.evaluation import evaluate
from imubench.pipeline.loading import load_session
from imubench.pipeline.score import SAMPLE_COLUMNS, per_sample_errors


@pytest.fixture(scope="module")
def folder_c(tmp_path_factory):
    return simulated_folder(tmp_path_factory, "C", 3)


def test_the_exported_samples_give_the_scores_and_statistics(folder_c):
    result = evaluate(load_session(folder_c, raw=True), method="truth", estimator="wb3", mask=[(5.0, 30.0)])
    cols = per_sample_errors(result)
    assert list(cols) == list(SAMPLE_COLUMNS)
    for name, dev in result.devices.items():
        mine = cols["device"] == name
        scored = mine & (cols["scored"] == 1)
        assert scored.sum() == dev.errors.n_samples
        assert (cols["in_mask"][mine] == ((cols["t_s"][mine] >= 5.0) & (cols["t_s"][mine] <= 30.0))).all()
        total = cols["total_err_deg"][scored]
        e = dev.errors
        assert np.sqrt(np.mean(total**2)) == pytest.approx(e.total_rmse_deg, rel=1e-12)
        assert np.sqrt(np.mean(cols["roll_err_deg"][scored] ** 2)) == pytest.approx(e.rms_roll_deg, rel=1e-12)
        assert np.sqrt(np.mean(cols["heading_err_deg"][scored] ** 2)) == pytest.approx(e.heading_rmse_deg, rel=1e-12)
        assert np.isnan(cols["total_err_deg"][mine & (cols["scored"] == 0)]).all()
        st = e.total_stats
        assert (st.mean, st.median, st.max) == pytest.approx((total.mean(), np.median(total), total.max()), rel=1e-12)
        assert st.p95 == pytest.approx(np.percentile(total, 95), rel=1e-12) and st.std == pytest.approx(total.std(), rel=1e-12)
        assert st.max >= st.p95 >= st.median and st.max <= 180


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_score_samples_round_trip(folder_c, tmp_path, suffix, capsys):
    out = tmp_path / f"s{suffix}"
    assert main(["score", str(folder_c), "--only", "ic3", "--method", "fast", "--samples", str(out)]) == 0
    assert "ic3: total error mean" in capsys.readouterr().out
    table = pd.read_csv(out) if suffix == ".csv" else pd.read_parquet(out)
    result = evaluate(load_session(folder_c, only=["ic3"]), method="fast")
    expect = per_sample_errors(result)
    assert list(table.columns) == list(SAMPLE_COLUMNS) and len(table) == len(expect["t_s"])
    np.testing.assert_allclose(table["total_err_deg"].to_numpy(float), expect["total_err_deg"], rtol=1e-8, equal_nan=True)
    assert main(["-q", "score", str(folder_c), "--only", "ic3", "--method", "fast", "--samples", str(out)]) == 2  # exists
    assert main(["-q", "score", str(folder_c), "--only", "ic3", "--method", "fast", "--samples", str(tmp_path / "s.txt")]) == 2


def test_the_score_json_records_its_provenance(folder_c, tmp_path):
    import hashlib
    import json

    from imubench import __version__

    out = tmp_path / "s.json"
    assert main(["-q", "score", str(folder_c), "--filter", "vqf9d", "--param", "tauAcc=0.5", "--method", "fast", "--json", str(out)]) == 0
    prov = json.loads(out.read_text())["provenance"]
    assert prov["imubench"] == __version__
    assert prov["estimator"] == {"name": "vqf9d", "params": {"tauAcc": 0.5}, "devices": ["wb3"]}
    assert prov["method"]["name"] == "fast" and prov["method"]["settings"] is None
    files = {Path(i["path"]).name: i for i in prov["inputs"]}
    assert set(files) == {"vicon.csv", "wb3.can.csv", "ic3.ic3.csv", "manifest.json", "truth.json"}
    for name, entry in files.items():
        data = (folder_c / name).read_bytes()
        assert entry["bytes"] == len(data) and entry["sha256"] == hashlib.sha256(data).hexdigest()


def test_printed_formats(folder_c, tmp_path, capsys):
    import io as _io
    import json

    args = ["score", str(folder_c), "--only", "ic3", "--method", "fast"]
    assert main([*args]) == 0  # not a terminal: plain, every line whole, no box drawing
    plain = capsys.readouterr().out
    assert "inclination" in plain and not any(ch in plain for ch in "┏━│└…")
    assert main([*args, "--format", "csv"]) == 0
    table = pd.read_csv(_io.StringIO(capsys.readouterr().out))
    assert list(table["device"]) == ["ic3"] and list(table["status"]) == ["ok"] and table["inclination_deg"].dtype == float
    assert "single_axis" in table["flags"][0]  # trial C: the alignment's flags travel with the row
    out = tmp_path / "s.json"
    assert main([*args, "--format", "json", "--json", str(out)]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(out.read_text())
    assert main([*args, "-q"]) == 0 and capsys.readouterr().out == ""  # a global option after the subcommand


def test_score_plot_writes_every_figure(folder_c, tmp_path):
    from imubench.pipeline.evaluation import AlignOptions
    from imubench.report.score_plots import plot_score
    from imubench.sync.ga_dtw import GaDtwSettings

    assert main(["-q", "score", str(folder_c), "--filter", "wb3", "--method", "fast", "--plot", str(tmp_path / "p")]) == 0
    for name in ("wb3", "ic3"):
        for kind in ("attitude", "errors", "distribution", "sync"):
            for suffix in (".png", ".pdf"):
                assert (tmp_path / "p" / f"{name}_{kind}{suffix}").stat().st_size > 5_000
    # the same figures from Python: GA+DTW's with its warp path (a small GA: the figure, not the fit, is tested);
    # none of the synchronisation for the truth
    session = load_session(folder_c, only=["ic3"])
    ga = evaluate(session, method="ga-dtw", options=AlignOptions(settings=GaDtwSettings(population=30, generations=5)))
    assert "ic3_sync.png" in plot_score(ga, tmp_path / "g")
    names = plot_score(evaluate(session, method="truth"), tmp_path / "q")
    assert sorted(names) == sorted(f"ic3_{k}{s}" for k in ("attitude", "errors", "distribution") for s in (".png", ".pdf"))


def test_cross_validation_is_printed(folder_c, capsys):
    import json

    assert main(["score", str(folder_c), "--only", "ic3", "--method", "fast", "--fit-on", "0:20", "--format", "plain"]) == 0
    line = next(t for t in capsys.readouterr().out.splitlines() if "held out" in t)
    assert main(["score", str(folder_c), "--only", "ic3", "--method", "fast", "--fit-on", "0:20", "--format", "json"]) == 0
    cv = json.loads(capsys.readouterr().out)["devices"]["ic3"]["cross_validation"]
    assert f"{cv['held_out']['total_rmse_deg']:.3f} deg on the rest" in line and "fitted on 0:20 s" in line


def test_a_failed_score_in_csv_keeps_its_numeric_columns_numeric(tmp_path, capsys):
    """A fit that fails its acceptance test (a device from another recording) is a row with status failed and why,
    and empty numeric cells: the columns are the same as for a good score, and each stays numeric."""
    import io as _io

    from conftest import REPO

    broad = REPO / "data" / "broad"
    args = ["score", "--reference", f"{broad / '02_undisturbed_slow_rotation_B.hdf5'}#optical",
            "--device", f"imu={broad / '07_undisturbed_fast_rotation_B.hdf5'}#imu", "--filter", "vqf9d", "--method", "fast",
            "--format", "csv"]
    assert main(args) == 3
    table = pd.read_csv(_io.StringIO(capsys.readouterr().out))
    from imubench.cli.tables import CSV_COLUMNS

    assert tuple(table.columns) == CSV_COLUMNS
    row = table.iloc[0]
    assert row["status"] == "failed" and isinstance(row["failure"], str) and row["failure"]
    assert table["total_deg"].isna().all() and table["total_deg"].dtype == float


def test_the_attitude_figure_draws_wrapped_angles_without_lines_across():
    """A yaw ramp through 180 deg: drawn in (-180, 180], broken where it wraps; unwrapped on request."""
    from scipy.spatial.transform import Rotation

    from imubench.report.score_plots import _broken, _euler_deg

    yaw = np.linspace(0, 3 * np.pi, 500)
    q = Rotation.from_euler("z", yaw[:, None]).as_quat(scalar_first=True)
    e = _euler_deg(q)
    assert e[:, 2].min() > -180 and e[:, 2].max() <= 180
    t, y = _broken(np.arange(500.0), e[:, 2])
    assert np.isnan(y).sum() == 1 and np.nanmax(np.abs(np.diff(y))) < 5
    assert _euler_deg(q, unwrap=True)[-1, 2] == pytest.approx(540, abs=1e-6)


def test_the_samples_motion_column_is_the_jsons_split(tmp_path_factory):
    """The samples file's `moving` rows of a device are the ones the JSON's by_motion counts, with the same RMS."""
    from conftest import simulated_folder

    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    result = evaluate(load_session(simulated_folder(tmp_path_factory, "B", 0), raw=True), method="truth", estimator="wb3")
    cols = per_sample_errors(result)
    for name, dev in result.devices.items():
        mine = (cols["device"] == name) & (cols["scored"] == 1)
        for flag, (n, st) in ((1, dev.errors.moving), (0, dev.errors.at_rest)):
            rows = mine & (cols["moving"] == flag)
            assert rows.sum() == n
            if n:
                assert np.sqrt(np.mean(cols["total_err_deg"][rows] ** 2)) == pytest.approx(st.rmse, rel=1e-12)
    assert all(dev.errors.at_rest[0] > 100 for dev in result.devices.values())  # trial B rests for 3 s first


def test_a_failed_score_with_samples_still_writes_its_json(tmp_path, capsys):
    """Every alignment failed (a device from another recording): the JSON is written (exit 3), the samples file is
    not (there are none), and the terminal says why."""
    from conftest import REPO

    broad = REPO / "data" / "broad"
    out, samples = tmp_path / "s.json", tmp_path / "s.csv"
    assert main(["-q", "score", "--reference", f"{broad / '02_undisturbed_slow_rotation_B.hdf5'}#optical",
                 "--device", f"imu={broad / '07_undisturbed_fast_rotation_B.hdf5'}#imu", "--filter", "vqf9d", "--method", "fast",
                 "--json", str(out), "--samples", str(samples)]) == 3
    import json

    doc = json.loads(out.read_text())
    assert doc["devices"]["imu"]["status"] == "failed" and "outputs" not in doc and not samples.exists()
    assert "no samples file written" in capsys.readouterr().err
