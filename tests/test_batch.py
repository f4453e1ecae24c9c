"""`imubench batch`: a small grid on a local Dask cluster, a failing job isolated, a rerun skipping finished jobs."""

import os

import pandas as pd
import pytest

from imubench.cli.main import main
from imubench.core.errors import ImubenchError
from imubench.estimators import EstimatorEntry
from imubench.experiments.batch import load_config

GRID = """
trials = ["D"]
seeds = [0, 1]
estimators = ["wb3", "vqf9d"]
methods = ["truth"]

[params]
wb3 = [{}, {not_a_parameter = 1.0}]
"""


def test_grid_runs_on_a_local_cluster_isolates_failures_and_skips_done_jobs(tmp_path, capsys):
    config = tmp_path / "grid.toml"
    config.write_text(GRID)
    out = tmp_path / "out"
    assert main(["batch", str(config), "--out", str(out), "--workers", "2"]) == 3  # one job family fails: the run reports it (exit 3)
    first = capsys.readouterr()
    assert "6 jobs: 6 run, 0 skipped" in first.out and "2 job(s) failed" in first.err
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 6 and list(table.columns)[:6] == ["job", "trial", "seed", "estimator", "params", "method"]
    failed = table[table["error"].notna()]
    assert len(failed) == 2 and failed["params"].str.contains("not_a_parameter").all() and "unknown WB-3 filter parameters" in failed["error"].iloc[0]
    ok = table[table["error"].isna()]
    assert (ok["total_rmse_deg"] > 0).all() and (ok["total_rmse_deg"] - ok["true_total_rmse_deg"]).abs().max() < 1e-12  # truth alignment
    assert pd.read_csv(out / "results.csv").shape == (6, table.shape[1])
    # rerun: the four finished jobs are skipped, the two failing ones are tried again
    assert main(["batch", str(config), "--out", str(out)]) == 3
    assert "6 jobs: 2 run, 4 skipped" in capsys.readouterr().out


@pytest.mark.parametrize(("text", "match"), [
    ('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["magic"]\n', "methods: \\['magic'\\]"),
    ('trials = []\nestimators = ["wb3"]\nmethods = ["fast"]\n', "trials: expected a non-empty list"),
    ('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["fast"]\nseeds = -1\n', "seeds"),
    ('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["fast"]\ncolour = 1\n', "unknown keys"),
    ('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["fast"]\nmask = "movement"\n', "mask: it selects the recordings' samples"),
])
def test_bad_configurations_name_the_file(tmp_path, text, match):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(ImubenchError, match=match) as err:
        load_config(bad)
    assert "bad.toml" in str(err.value)


def _kill(imu, **params):
    os._exit(9)  # a crash in compiled code, the OOM killer: the worker process dies mid-job


#: the estimator "killer", as the registry takes one
KILLER = EstimatorEntry("killer", _kill, None, "killer_enu", needs_mag=False)


def _killer_plugin():
    from distributed import WorkerPlugin

    class InstallKiller(WorkerPlugin):
        """Adds the estimator "killer" on every worker, restarted ones too."""

        def setup(self, worker):
            from imubench import estimators

            estimators.BUILTIN["killer"] = "test_batch:KILLER"

    return InstallKiller()


def test_a_job_that_kills_its_worker_is_a_failed_row_and_the_rest_finish(tmp_path, capsys):
    import dask
    from dask.distributed import Client, LocalCluster

    from imubench.experiments.batch import CLUSTER_CONFIG

    config = tmp_path / "grid.toml"
    config.write_text('trials = ["D"]\nestimators = ["killer", "wb3"]\nmethods = ["truth"]\n')
    out = tmp_path / "out"
    with dask.config.set(CLUSTER_CONFIG), \
            LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        client.register_plugin(_killer_plugin())
        code = main(["-q", "batch", str(config), "--out", str(out), "--scheduler", cluster.scheduler_address])
    assert code == 3
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 2
    killed = table[table["estimator"] == "killer"]
    assert len(killed) == 1 and "worker died" in killed["error"].iloc[0]
    assert table[table["estimator"] == "wb3"]["error"].isna().all()


def test_batch_refuses_a_folder_that_is_not_its_own_and_a_huge_grid(tmp_path, capsys):
    config = tmp_path / "grid.toml"
    config.write_text('trials = ["D"]\nestimators = ["wb3"]\nmethods = ["truth"]\n')
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "results.csv").write_text("my own table\n")
    for extra in ([], ["--force"]):
        assert main(["-q", "batch", str(config), "--out", str(mine), *extra]) == 2
    assert (mine / "results.csv").read_text() == "my own table\n"
    assert "not a batch output" in capsys.readouterr().err
    config.write_text('trials = ["D"]\nseeds = 3000000\nestimators = ["wb3"]\nmethods = ["truth"]\n')
    assert main(["-q", "batch", str(config), "--out", str(tmp_path / "big")]) == 2
    assert "3000000 jobs" in capsys.readouterr().err and not (tmp_path / "big").exists()
    config.write_text('trials = ["D"]\nestimators = ["wb3"]\nmethods = ["truth"]\n[params]\nwb3 = [{when = 1979-05-27}]\n')
    assert main(["-q", "batch", str(config), "--out", str(tmp_path / "date")]) == 2
    assert "params.wb3.when" in capsys.readouterr().err


def test_an_interrupted_batch_writes_the_table_of_what_finished(tmp_path, monkeypatch, capsys):
    from imubench.experiments import batch

    config = tmp_path / "grid.toml"
    config.write_text('trials = ["D"]\nseeds = 3\nestimators = ["wb3"]\nmethods = ["truth"]\n')
    real = batch._write_job
    calls = []

    def interrupt_after_first(jobs_dir, rows):
        calls.append(rows)
        if len(calls) > 1:
            raise KeyboardInterrupt  # Ctrl-C arriving once the first job is done
        return real(jobs_dir, rows)

    monkeypatch.setattr(batch, "_write_job", interrupt_after_first)
    out = tmp_path / "out"
    assert main(["-q", "batch", str(config), "--out", str(out)]) == 130
    assert "interrupted: 1 job(s) finished" in capsys.readouterr().err
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 1 and table["error"].isna().all()


def test_batch_over_real_recordings_gives_a_table_and_a_figure_per_recording(tmp_path_factory, tmp_path):
    from conftest import BROAD_02, simulated_folder

    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    rec = simulated_folder(tmp_path_factory, "D", 4)
    config = tmp_path / "grid.toml"
    config.write_text(f'recordings = ["{rec}", "{BROAD_02}", {{reference = "{BROAD_02}#optical", devices = {{vqf = "{BROAD_02}#imu"}}}}]\n'
                      'estimators = ["vqf9d"]\nmethods = ["fast"]\n')
    out = tmp_path / "out"
    assert main(["-q", "batch", str(config), "--out", str(out)]) == 0
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 4 and table["error"].isna().all()  # wb3 and ic3 of the folder, imu of the file, vqf of the table
    assert set(table.loc[table["device"] == "ic3", "estimator"]) == {"-"}  # the InertiaCube3's own attitude
    broad = table[table["device"] == "imu"]["total_rmse_deg"].iloc[0]
    session = load_session(reference=f"{BROAD_02}#optical", devices=[("imu", f"{BROAD_02}#imu")], raw=True)
    assert broad == evaluate(session, method="fast", estimator="vqf9d").devices["imu"].errors.total_rmse_deg
    assert table[table["device"] == "vqf"]["total_rmse_deg"].iloc[0] == broad  # the same file given as streams
    summary = (out / "summary.md").read_text()
    assert f"## {rec.name}" in summary and f"## {BROAD_02.name}" in summary and "own attitude, fast, ic3" in summary
    for name in (rec.name, BROAD_02.name):
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000 and (out / "figures" / f"{name}.pdf").exists()


def test_the_summary_ranks_fitted_and_absolute_apart_and_lists_failures(tmp_path):
    """A physics job and a fast job are ranked in separate tables, a failed job is listed with its reason, and a
    recording whose every job failed links no figure (none is drawn)."""
    import pandas as pd

    from imubench.experiments.batch import group_of
    from imubench.report.batch import write_summary

    base = {"trial": None, "seed": None, "params": "{}", "recording": "/data/a.hdf5", "device": "imu", "rms_roll_deg": 0.1,
            "rms_pitch_deg": 0.1, "rms_yaw_deg": 0.1, "heading_rmse_deg": 0.5, "inclination_rmse_deg": 0.2, "error": None}
    rows = [base | {"job": "1", "estimator": "wb3", "method": "fast", "total_rmse_deg": 0.9},
            base | {"job": "2", "estimator": "wb3", "method": "physics", "total_rmse_deg": 1.2},
            base | {"job": "3", "estimator": "vqf9d", "method": "fast", "total_rmse_deg": None, "error": "alignment failed: gyro_residual"},
            base | {"job": "4", "estimator": "wb3", "method": "fast", "recording": "/data/b.hdf5", "total_rmse_deg": None,
                    "error": "ImubenchError: bad file"}]
    write_summary(pd.DataFrame(rows), tmp_path, group_of)
    text = (tmp_path / "summary.md").read_text()
    a = text.split("## a.hdf5")[1].split("## b.hdf5")[0]
    absolute, fitted = a.split("Fitted scores")
    assert "wb3, physics, imu" in absolute and "wb3, fast, imu" in fitted and "wb3, physics" not in fitted
    assert "- vqf9d, fast, imu, job 3: alignment failed: gyro_residual" in a
    assert "![a.hdf5](figures/a.hdf5.png)" in a and (tmp_path / "figures" / "a.hdf5.png").exists()
    b = text.split("## b.hdf5")[1]
    assert "bad file" in b and "![" not in b and not (tmp_path / "figures" / "b.hdf5.png").exists()


def test_a_grids_mask_is_the_recordings_not_the_simulated_trials(tmp_path):
    """A simulated trial holds no BROAD mask: its jobs score every sample, the recordings' the mask's."""
    from conftest import BROAD_02

    config = tmp_path / "grid.toml"
    config.write_text(f'trials = ["A"]\nrecordings = ["{BROAD_02}"]\nestimators = ["vqf9d"]\nmethods = ["fast"]\nmask = "movement"\n')
    jobs = load_config(config)
    assert {(j.trial, j.mask) for j in jobs} == {("A", ""), ("", "movement")}
