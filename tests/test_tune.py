"""imubench tune: a grid over recordings, the TAGP, the region near it, and a resumed run."""

import json
import re

import pandas as pd
import pytest
from conftest import REPO

from imubench.cli.main import main
from imubench.core.errors import ImubenchError
from imubench.tune import load_tune_config

BROAD = REPO / "data" / "broad"


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    d = tmp_path_factory.mktemp("tune")
    config = d / "tune.toml"
    config.write_text(f'estimator = "wb3"\ntrials = ["D"]\nseeds = 1\nrecordings = ["{BROAD / "02_undisturbed_slow_rotation_B.hdf5"}", '
                      f'"{BROAD / "10_undisturbed_slow_translation_A.hdf5"}"]\n[grid]\nacc_var_floor_g2 = [1e-4, 1e-3, 1e-2]\n')
    out = d / "out"
    assert main(["-q", "tune", str(config), "--out", str(out)]) == 0
    return config, out


def test_the_tagp_is_the_least_mean_error_and_no_worse_than_the_defaults(tuned):
    """Recomputed from the batch table with pandas: the TAGP is the point of least mean total error over the recordings
    every point scored, the region is every point within 0.5 deg of it, and the defaults are among the points; BROAD 10,
    where physics fails for every point, is left out and named."""
    _, out = tuned
    result = json.loads((out / "tune.json").read_text())
    table = pd.read_csv(out / "results.csv")
    ok = table[table["error"].isna() & (table["estimator"] != "-")]
    assert "10_undisturbed_slow_translation_A.hdf5" in result["unscored_recordings"]
    assert len(result["recordings"]) == 2
    means = ok.groupby("params")["total_rmse_deg"].mean()
    assert ok.groupby("params").size().eq(2).all()  # trial D and BROAD 02, for each of the 4 points
    best = means.idxmin()
    assert json.loads(best) == result["tagp"]["params"] and result["tagp"]["mean_deg"] == pytest.approx(means.min(), rel=1e-12)
    assert result["tagp"]["mean_deg"] <= result["defaults"]["mean_deg"]
    assert sorted(result["region"]) == sorted(p["label"] for p in result["points"]
                                              if p["mean_deg"] is not None and p["mean_deg"] <= means.min() + 0.5)
    assert (out / "figures" / "tune_acc_var_floor_g2.png").stat().st_size > 20_000
    text = (out / "tune.md").read_text()
    assert f"TAGP: **{result['tagp']['label']}**" in text and "Left out of the TAGP" in text


def test_a_rerun_resumes_and_runs_only_what_is_missing(tuned, capsys):
    """A job file removed (as an interrupted run leaves it) is the only job a rerun runs; the result is the same."""
    config, out = tuned
    before = json.loads((out / "tune.json").read_text())
    victim = next(p for p in sorted((out / "jobs").glob("*.json")) if not p.name.endswith(".error.json"))
    victim.unlink()
    assert main(["tune", str(config), "--out", str(out)]) == 0
    assert "5 run, 7 skipped" in capsys.readouterr().err  # the one removed, and the four failed ones (BROAD 10), tried again
    assert json.loads((out / "tune.json").read_text())["tagp"] == before["tagp"]


@pytest.mark.parametrize(("text", "message"), [
    ('estimator = "nope"\ntrials = ["D"]\n[grid]\na = [1]\n', "estimator: expected one of"),
    ('estimator = "wb3"\ntrials = ["D"]\n', "grid: expected a table"),
    ('estimator = "wb3"\ntrials = ["D"]\nmethod = "none"\n[grid]\na = [1]\n', "method: expected an alignment method"),
    ('estimator = "wb3"\ntrials = ["D"]\nseed = 2\n[grid]\na = [1]\n', "unknown keys ['seed']"),
])
def test_a_bad_tuning_configuration_names_the_file_and_the_key(tmp_path, text, message):
    config = tmp_path / "t.toml"
    config.write_text(text)
    with pytest.raises(ImubenchError, match=re.escape(message)) as err:
        load_tune_config(config)
    assert "t.toml" in str(err.value)
