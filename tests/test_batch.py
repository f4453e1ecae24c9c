"""`imubench batch`: a small grid on a local Dask cluster, a failing job isolated, a rerun skipping finished jobs."""

import pandas as pd
import pytest

from imubench.batch import load_config
from imubench.cli.main import main
from imubench.core.errors import ImubenchError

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
    assert main(["batch", str(config), "--out", str(out), "--workers", "2"]) == 2  # one job family fails, the run reports it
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
    assert main(["batch", str(config), "--out", str(out)]) == 2
    assert "6 jobs: 2 run, 4 skipped" in capsys.readouterr().out


@pytest.mark.parametrize(("text", "match"), [
    ('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["magic"]\n', "methods: \\['magic'\\]"),
    ('trials = []\nestimators = ["wb3"]\nmethods = ["fast"]\n', "trials: expected a non-empty list"),
    ('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["fast"]\nseeds = -1\n', "seeds"),
    ('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["fast"]\ncolour = 1\n', "unknown keys"),
])
def test_bad_configurations_name_the_file(tmp_path, text, match):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(ImubenchError, match=match) as err:
        load_config(bad)
    assert "bad.toml" in str(err.value)
