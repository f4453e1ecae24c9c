"""imubench tune: a grid over recordings, the TAGP, the region near it, and a resumed run."""

import json
import re

import numpy as np
import pandas as pd
import pytest
from conftest import REPO

from imubench.cli.main import main
from imubench.core.errors import ImubenchError
from imubench.experiments.tune import load_tune_config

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
    assert ok.groupby("params").size().eq(2).all() and len(means) == 3  # trial D and BROAD 02 for each point: the grid's
    # 1e-4 is the defaults' acc_var_floor_g2, run once
    best = means.idxmin()
    assert json.loads(best) == result["tagp"]["params"] and result["tagp"]["mean_deg"] == pytest.approx(means.min(), rel=1e-12)
    assert result["tagp"]["mean_deg"] <= result["defaults"]["mean_deg"]
    assert result["spread_deg"] == pytest.approx(means.max() - means.min(), rel=1e-12)
    assert result["region_informative"] == (len(result["region"]) < len(means))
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
    # the one removed, and the three failed ones (BROAD 10), tried again: three points (the grid's 1e-4 is the defaults)
    assert "9 jobs: 4 run, 5 skipped" in capsys.readouterr().err
    assert json.loads((out / "tune.json").read_text())["tagp"] == before["tagp"]


@pytest.mark.parametrize(("text", "message"), [
    ('estimator = "nope"\ntrials = ["D"]\n[grid]\na = [1]\n', "estimator: expected one of"),
    ('estimator = "wb3"\ntrials = ["D"]\n', "expected a [grid] of values or a [space] of ranges"),
    ('estimator = "wb3"\ntrials = ["D"]\n[space]\na = {low = 0.0, high = 1.0, log = true}\n', "space.a: a log range needs low > 0"),
    ('estimator = "wb3"\ntrials = ["D"]\n[space]\na = [1, 2]\n', "space.a: expected {low = ..., high = ..."),
    ('estimator = "wb3"\ntrials = ["D"]\n[space]\na = {low = 1, high = 2}\n[search]\ntrials = 0\n', "search.trials: expected a positive"),
    ('estimator = "wb3"\ntrials = ["D"]\n[grid]\na = [1]\n[search]\ntrials = 3\n', "search: a [search] goes with a [space]"),
    ('estimator = "wb3"\ntrials = ["D"]\nmethod = "rig"\n[grid]\na = [1]\n', 'rig: method "rig" takes a rig file'),
    ('estimator = "wb3"\ntrials = ["D"]\nrig = "r.json"\n[grid]\na = [1]\n', 'rig: method "rig" takes a rig file'),
    ('estimator = "wb3"\ntrials = ["D"]\nmethod = "rig"\nrig = "nowhere.json"\n[grid]\na = [1]\n', "rig: 'nowhere.json' is not a file"),
    ('estimator = "wb3"\ntrials = ["D"]\nmethod = "truth"\n[grid]\na = [1]\n', "method: expected an alignment method"),
    ('estimator = "wb3"\ntrials = ["D"]\nmask = 3\n[grid]\na = [1]\n', "mask: expected the name of a mask"),
    ('estimator = "wb3"\ntrials = ["D"]\nseed = 2\n[grid]\na = [1]\n', "unknown keys ['seed']"),
])
def test_a_bad_tuning_configuration_names_the_file_and_the_key(tmp_path, text, message):
    config = tmp_path / "t.toml"
    config.write_text(text)
    with pytest.raises(ImubenchError, match=re.escape(message)) as err:
        load_tune_config(config)
    assert "t.toml" in str(err.value)


@pytest.fixture(scope="module")
def searched(tmp_path_factory):
    d = tmp_path_factory.mktemp("search")
    config = d / "search.toml"
    config.write_text('estimator = "wb3"\ntrials = ["D"]\nseeds = 2\n'
                      '[space]\nacc_var_floor_g2 = {low = 1e-4, high = 3e-2, log = true}\n[search]\ntrials = 4\nseed = 3\nbatch = 3\n')
    out = d / "out"
    assert main(["-q", "tune", str(config), "--out", str(out)]) == 0
    return config, out


def test_an_optuna_search_finds_the_least_mean_error_among_its_points(searched):
    """The defaults and 4 points from TPE (two rounds of 3 and 1), inside the range; the TAGP is the point of least mean
    error in the batch table (recomputed with pandas); the figure shows every point."""
    _, out = searched
    result = json.loads((out / "tune.json").read_text())
    table = pd.read_csv(out / "results.csv")
    assert len(result["points"]) == 5 and len(table) == 10  # 5 points on trial D with 2 seeds
    values = [p["params"]["acc_var_floor_g2"] for p in result["points"] if p["params"]]
    assert len(set(values)) == 4 and all(1e-4 <= v <= 3e-2 for v in values)
    means = table[table["error"].isna()].groupby("params")["total_rmse_deg"].mean()
    assert json.loads(means.idxmin()) == result["tagp"]["params"] and result["tagp"]["mean_deg"] == pytest.approx(means.min(), rel=1e-12)
    assert result["search"]["seed"] == 3 and not result["slices_held"]
    assert len(result["slices"]["acc_var_floor_g2"]) == 4
    assert (out / "figures" / "tune_acc_var_floor_g2.png").stat().st_size > 20_000
    assert "Searched by optuna TPE" in (out / "tune.md").read_text()


def test_a_search_resumed_asks_the_same_points_and_runs_only_what_is_missing(searched, capsys):
    """The sampler is seeded and told the same results, so a rerun asks the same points in the same order and finds
    their jobs done: only the job removed (as an interrupted run leaves it) runs again."""
    config, out = searched
    before = json.loads((out / "tune.json").read_text())
    victim = sorted((out / "jobs").glob("*.json"), key=lambda p: p.stat().st_mtime)[-1]  # one of the last round's
    victim.unlink()
    assert main(["tune", str(config), "--out", str(out)]) == 0
    assert "1 run, 9 skipped" in capsys.readouterr().err
    after = json.loads((out / "tune.json").read_text())
    assert [p["params"] for p in after["points"]] == [p["params"] for p in before["points"]]
    assert after["tagp"] == before["tagp"]


def test_the_shipped_search_example_names_a_rig_that_is_broad_02s_calibration():
    """examples/tune_search.toml scores the BROAD trials by examples/broad_02_rig.json: it loads, its jobs carry the rig,
    and the rig is what `imubench calibrate` makes of BROAD 02 today (its q_body and north to 1e-9)."""
    from imubench.pipeline.evaluation import calibrate
    from imubench.pipeline.loading import load_rig, load_session

    config = load_tune_config(REPO / "examples" / "tune_search.toml")
    assert config.method == "rig" and {j.rig for j in config.jobs() if j.recording} == {str(REPO / "examples" / "broad_02_rig.json")}
    assert len({j.id for j in config.jobs()}) == len(config.jobs())
    shipped = load_rig(REPO / "examples" / "broad_02_rig.json")
    b02 = BROAD / "02_undisturbed_slow_rotation_B.hdf5"
    fresh = calibrate(load_session(reference=f"{b02}#optical", devices=[("imu", f"{b02}#imu")], raw=True))
    assert abs(fresh.as_dict()["north_heading_deg"] - shipped.as_dict()["north_heading_deg"]) < 1e-9
    assert max(abs(a - b) for a, b in zip(fresh.devices["imu"].q_body, shipped.devices["imu"].q_body)) < 1e-9
    assert max(abs(a - b) for a, b in zip(fresh.up_world, shipped.up_world)) < 1e-9 and abs(fresh.tilt_deg - shipped.tilt_deg) < 1e-9
    assert shipped.weak == ()


def test_a_search_interrupted_between_rounds_keeps_its_jobs_and_goes_on(tmp_path, monkeypatch, capsys):
    """Ctrl-C while the search asks its next points (outside a run of jobs): exit 130, said, the first round kept;
    the rerun asks the same first points, finds them done, and runs only the rest."""
    import optuna

    config = tmp_path / "s.toml"
    config.write_text('estimator = "wb3"\ntrials = ["D"]\nseeds = 1\n[space]\nacc_var_floor_g2 = {low = 1e-4, high = 3e-2, log = true}\n'
                      '[search]\ntrials = 3\nseed = 1\nbatch = 2\n')
    real, asked = optuna.study.Study.ask, []

    def ask(self, *args, **kwargs):
        asked.append(1)
        if len(asked) == 3:  # the second round's first point
            raise KeyboardInterrupt
        return real(self, *args, **kwargs)

    monkeypatch.setattr(optuna.study.Study, "ask", ask)
    out = tmp_path / "out"
    assert main(["-q", "tune", str(config), "--out", str(out)]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert len(list((out / "jobs").glob("*.json"))) == 3  # the defaults and the first round's two points
    assert len(pd.read_csv(out / "results.csv")) == 3  # and their table, written as the search stopped
    monkeypatch.setattr(optuna.study.Study, "ask", real)
    assert main(["tune", str(config), "--out", str(out)]) == 0
    assert "1 run, 3 skipped" in capsys.readouterr().err


def test_a_tuning_scored_as_broad_evaluates_gives_each_trials_own_score(tmp_path):
    """method = "none" over the movement mask (the dataset's own alignment, BROAD's evaluation): each point's error on a
    trial is what `imubench score --method none --mask movement` gives it, to 1e-6 deg."""
    from imubench.pipeline import evaluate, load_session

    trial, other = BROAD / "02_undisturbed_slow_rotation_B.hdf5", BROAD / "10_undisturbed_slow_translation_A.hdf5"
    config = tmp_path / "tune.toml"
    config.write_text(f'estimator = "vqf9d"\nrecordings = ["{trial}", "{other}"]\nmethod = "none"\nmask = "movement"\n[grid]\n'
                      'tauAcc = [1.0, 5.0]\n')
    out = tmp_path / "out"
    assert main(["-q", "tune", str(config), "--out", str(out)]) == 0
    result = json.loads((out / "tune.json").read_text())
    assert "over the mask movement" in result["recordings_scored_by"]["recordings"]
    session = load_session(reference=f"{trial}#optical", devices=[("imu", f"{trial}#imu")], raw=True)
    for point in result["points"]:
        expected = evaluate(session, method="none", estimator="vqf9d", params=point["params"], mask="movement").devices["imu"]
        assert point["errors_deg"][trial.name] == pytest.approx(expected.errors.total_rmse_deg, abs=1e-6), point["label"]
        assert point["mean_deg"] == pytest.approx(np.mean(list(point["errors_deg"].values())))
    # BROAD's group means at the TAGP: 02 is the rotation group, 10 the translation one, both undisturbed and slow
    groups, tagp = result["groups"]["tagp"], result["tagp"]["errors_deg"]
    assert groups["rotation"] == {"mean": pytest.approx(tagp[trial.name]), "n": 1}
    assert groups["translation"] == {"mean": pytest.approx(tagp[other.name]), "n": 1}
    assert groups["slow"] == {"mean": pytest.approx(result["tagp"]["mean_deg"]), "n": 2} and "fast" not in groups
    assert result["groups"]["minimum"]["rotation"]["mean"] == pytest.approx(min(p["errors_deg"][trial.name] for p in result["points"]))
    assert f"| rotation | 1 | {tagp[trial.name]:.3f} |" in (out / "tune.md").read_text()
    # two points 0.0x deg apart: the 0.5 deg margin holds both, and the report says it tells nothing
    assert result["spread_deg"] < 0.5 and not result["region_informative"]
    assert "the margin holds every point: it says nothing here" in (out / "tune.md").read_text()
    everything = evaluate(session, method="none", estimator="vqf9d").devices["imu"].errors.total_rmse_deg
    assert abs(result["defaults"]["mean_deg"] - everything) > 1e-3  # the mask is applied, not ignored
    with pytest.raises(ImubenchError, match="mask: it selects the recordings' samples"):
        bad = tmp_path / "bad.toml"
        bad.write_text('estimator = "vqf9d"\ntrials = ["D"]\nmask = "movement"\n[grid]\ntauAcc = [1.0]\n')
        load_tune_config(bad)


def test_a_grid_point_that_is_the_defaults_or_given_twice_runs_once(tmp_path):
    """VQF's default tauAcc is 3: a grid of [3, 5, 5] is the defaults and one point, two jobs per trial, not four."""
    config = tmp_path / "tune.toml"
    config.write_text('estimator = "vqf9d"\ntrials = ["D"]\n[grid]\ntauAcc = [3.0, 5.0, 5.0]\n')
    tune = load_tune_config(config)
    assert tune.points == ((), (("tauAcc", 5.0),)) and len(tune.jobs()) == 2
    config.write_text('estimator = "vqf9d"\ntrials = ["D"]\n[grid]\ntauAcc = [3.0]\ntauMag = [9.0, 2.0]\n')
    assert load_tune_config(config).points == ((), (("tauAcc", 3.0), ("tauMag", 2.0)))
