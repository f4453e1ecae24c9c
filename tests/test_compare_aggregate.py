"""imubench compare across a dataset's recordings: BROAD's groups of trials, group means, the ranking and its test."""

import csv
import json

import numpy as np
import pytest
from scipy import stats

from imubench.cli.main import main
from imubench.pipeline import BROAD_GROUPS, group_means, trial_groups
from imubench.report.aggregate import aggregate
from imubench.report.compare import Run, _envelope, _wrap

#: BROAD's 39 trials and the groups its data_mat/trials.json puts each in (Laidig et al., Data 6(7):72, 2021, CC BY 4.0),
#: as (trial numbers, groups besides all_trials).
_U = "undisturbed"
BROAD_TRIALS = {
    "01_undisturbed_slow_rotation_A": (_U, "rotation", "slow", "no_breaks"),
    "02_undisturbed_slow_rotation_B": (_U, "rotation", "slow", "no_breaks"),
    "03_undisturbed_slow_rotation_C": (_U, "rotation", "slow", "no_breaks"),
    "04_undisturbed_slow_rotation_with_breaks_A": (_U, "rotation", "slow", "with_breaks"),
    "05_undisturbed_slow_rotation_with_breaks_B": (_U, "rotation", "slow", "with_breaks"),
    "06_undisturbed_fast_rotation_A": (_U, "rotation", "fast", "no_breaks"),
    "07_undisturbed_fast_rotation_B": (_U, "rotation", "fast", "no_breaks"),
    "08_undisturbed_fast_rotation_with_breaks_A": (_U, "rotation", "fast", "with_breaks"),
    "09_undisturbed_fast_rotation_with_breaks_B": (_U, "rotation", "fast", "with_breaks"),
    "10_undisturbed_slow_translation_A": (_U, "translation", "slow", "no_breaks"),
    "11_undisturbed_slow_translation_B": (_U, "translation", "slow", "no_breaks"),
    "12_undisturbed_slow_translation_C": (_U, "translation", "slow", "no_breaks"),
    "13_undisturbed_slow_translation_with_breaks_A": (_U, "translation", "slow", "with_breaks"),
    "14_undisturbed_slow_translation_with_breaks_B": (_U, "translation", "slow", "with_breaks"),
    "15_undisturbed_fast_translation_A": (_U, "translation", "fast", "no_breaks"),
    "16_undisturbed_fast_translation_B": (_U, "translation", "fast", "no_breaks"),
    "17_undisturbed_fast_translation_with_breaks_A": (_U, "translation", "fast", "with_breaks"),
    "18_undisturbed_fast_translation_with_breaks_B": (_U, "translation", "fast", "with_breaks"),
    "19_undisturbed_slow_combined_240s": (_U, "combined", "slow", "no_breaks"),
    "20_undisturbed_slow_combined_360s": (_U, "combined", "slow", "no_breaks"),
    "21_undisturbed_fast_combined": (_U, "combined", "fast", "no_breaks"),
    "22_undisturbed_fast_combined_240s": (_U, "combined", "fast", "no_breaks"),
    "23_undisturbed_fast_combined_360s": (_U, "combined", "fast", "no_breaks"),
    "24_disturbed_tapping_A": ("disturbed", "tapping"),
    "25_disturbed_tapping_B": ("disturbed", "tapping"),
    "26_disturbed_phone_vibration_A": ("disturbed", "vibration"),
    "27_disturbed_phone_vibration_B": ("disturbed", "vibration"),
    "28_disturbed_stationary_magnet_A": ("disturbed", "stationary_magnet"),
    "29_disturbed_stationary_magnet_B": ("disturbed", "stationary_magnet"),
    "30_disturbed_stationary_magnet_C": ("disturbed", "stationary_magnet"),
    "31_disturbed_stationary_magnet_D": ("disturbed", "stationary_magnet"),
    "32_disturbed_attached_magnet_1cm": ("disturbed", "attached_magnet"),
    "33_disturbed_attached_magnet_2cm": ("disturbed", "attached_magnet"),
    "34_disturbed_attached_magnet_3cm": ("disturbed", "attached_magnet"),
    "35_disturbed_attached_magnet_4cm": ("disturbed", "attached_magnet"),
    "36_disturbed_attached_magnet_5cm": ("disturbed", "attached_magnet"),
    "37_disturbed_office_A": ("disturbed", "office_environment"),
    "38_disturbed_office_B": ("disturbed", "office_environment"),
    "39_disturbed_mixed": ("disturbed", "mixed"),
}


@pytest.mark.parametrize("suffix", ["", ".hdf5", ".hdf5#optical", ".mat"])
def test_every_broad_trial_is_in_the_groups_broad_puts_it_in(suffix):
    for name, groups in BROAD_TRIALS.items():
        assert set(trial_groups(name + suffix)) == {"all_trials", *groups}, name
        assert list(trial_groups(name + suffix)) == [g for g in BROAD_GROUPS if g in trial_groups(name + suffix)]  # BROAD's order


def test_a_name_outside_broads_scheme_is_in_all_trials_and_in_the_groups_its_patterns_give():
    assert trial_groups("sim/B") == ("all_trials",)
    assert trial_groups("repoimu/pendulum_3.csv", {"pendulum": ["*pendulum*"], "tstick": ["*tstick*"]}) == ("all_trials", "pendulum")
    # a pattern adds to BROAD's groups, never removes one
    assert trial_groups("02_undisturbed_slow_rotation_B.hdf5", {"mine": ["02_*"]})[-1] == "mine"


def test_group_means_weigh_every_recording_alike_as_broad_does():
    values = {"02_undisturbed_slow_rotation_B": 1.0, "07_undisturbed_fast_rotation_B": 2.0, "16_undisturbed_fast_translation_B": 6.0,
              "30_disturbed_stationary_magnet_C": 5.0}
    g = group_means(values)
    assert g["all_trials"] == {"mean": 3.5, "n": 4}
    assert g["undisturbed"] == {"mean": 3.0, "n": 3}
    assert g["fast"] == {"mean": 4.0, "n": 2} and g["rotation"] == {"mean": 1.5, "n": 2}
    assert g["stationary_magnet"] == {"mean": 5.0, "n": 1}
    assert "tapping" not in g  # a group with no recording is left out
    assert list(g) == [x for x in BROAD_GROUPS if x in g]


def _run(label, recording, rmse, kind="fitted", heading=None, status="ok"):
    return Run(label, recording, recording, "imu", "fast" if kind == "fitted" else "physics", kind, status,
               {"rmse": rmse} if status == "ok" else None, {}, None, heading_rmse=heading)


RECS = ["02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B", "10_undisturbed_slow_translation_A",
        "16_undisturbed_fast_translation_B", "30_disturbed_stationary_magnet_C"]


def test_the_ranking_is_on_the_recordings_every_run_scored_and_its_test_is_a_t_interval_over_recordings():
    """A run that failed on the hardest recording does not rank first by leaving it out; the second run's test is the mean
    of the per-recording differences with scipy's t interval over them."""
    rng = np.random.default_rng(3)
    base = np.array([1.0, 1.5, 0.8, 3.0, 2.5])
    worse = base + 0.3 + rng.normal(0.0, 0.05, 5)
    runs = [_run("A", r, v) for r, v in zip(RECS, base)] + [_run("B", r, v) for r, v in zip(RECS, worse)]
    runs += [_run("C", r, 0.9 * v) for r, v in zip(RECS[:3], base[:3])]  # better where it scored ...
    runs += [_run("C", r, 0.0, status="failed: north_not_identified") for r in RECS[3:]]  # ... and failed on the hard ones
    (agg,) = aggregate(runs)
    rows = {r["label"]: r for r in agg["runs"]}
    assert agg["common"] == RECS[:3]
    assert rows["C"]["n"] == 3 and rows["C"]["failed"] == 2 and rows["C"]["mean_deg"] == pytest.approx(np.mean(0.9 * base[:3]))
    assert [r["label"] for r in agg["runs"]] == ["C", "A", "B"]  # on the common three, C is best
    assert rows["A"]["mean_deg"] == pytest.approx(base.mean()) and rows["A"]["median_deg"] == pytest.approx(np.median(base))
    diff = worse[:3] - 0.9 * base[:3]
    t = rows["B"]["test"]
    lo, hi = stats.t.interval(0.95, len(diff) - 1, loc=diff.mean(), scale=stats.sem(diff))
    assert t["baseline"] == "C" and t["n_recordings"] == 3
    assert t["difference_deg"] == pytest.approx(diff.mean()) and t["ci_deg"] == pytest.approx([lo, hi])
    assert t["verdict"] == "first better"
    assert rows["B"]["groups"]["undisturbed"] == {"mean": pytest.approx(worse[:4].mean()), "n": 4}


def test_the_verdict_across_recordings_follows_from_its_interval():
    same = [_run("A", r, 1.0 + k) for k, r in enumerate(RECS)] + [_run("B", r, 1.0 + k + 0.001 * (-1) ** k) for k, r in enumerate(RECS)]
    (agg,) = aggregate(same, margin_deg=0.05)
    assert agg["runs"][1]["test"]["verdict"] == "no difference"
    scattered = [_run("A", r, 1.0) for r in RECS] + [_run("B", r, 1.0 + d) for r, d in zip(RECS, (0.5, -0.4, 0.6, -0.5, 0.1))]
    (agg,) = aggregate(scattered)
    assert agg["runs"][1]["test"]["verdict"] == "undecided"
    two = [_run("A", r, 1.0) for r in RECS[:2]] + [_run("B", r, 2.0) for r in RECS[:2]]
    assert aggregate(two)[0]["runs"][1]["test"]["verdict"] == "first better"  # two equal gaps of 1 deg: an interval of no width
    nowhere = [_run("A", r, 1.0 + k) for k, r in enumerate(RECS)] + [_run("N", r, 0.0, status="failed: no earth frame") for r in RECS]
    (agg,) = aggregate(nowhere)  # a run that scored nothing is listed, unranked, and empties no common set
    assert agg["common"] == RECS and [(r["label"], r["rank"], r["failed"]) for r in agg["runs"]] == [("A", 1, 0), ("N", None, 5)]
    one_each = [_run("A", RECS[0], 1.0), _run("B", RECS[1], 2.0)]
    (agg,) = aggregate(one_each)
    assert agg["common"] == [] and all(r["rank"] is None for r in agg["runs"])  # nothing both scored: no ranking


def test_kinds_are_ranked_apart_and_the_component_chooses_the_error():
    runs = [_run("F", r, 1.0, heading=3.0) for r in RECS[:2]] + [_run("G", r, 2.0, heading=0.5) for r in RECS[:2]]
    runs += [_run("P", r, 0.1, kind="absolute") for r in RECS[:2]]
    aggs = {a["kind"]: a for a in aggregate(runs)}
    assert set(aggs) == {"fitted", "absolute"}
    assert [r["label"] for r in aggs["fitted"]["runs"]] == ["F", "G"]
    heading = {a["kind"]: a for a in aggregate(runs, component="heading")}
    assert [r["label"] for r in heading["fitted"]["runs"]] == ["G", "F"]
    assert heading["absolute"]["runs"][0]["n"] == 0  # no heading RMSE in its input: not scored on it
    with pytest.raises(ValueError, match="component"):
        aggregate(runs, component="yaw")


def _batch(folder, rows):
    folder.mkdir()
    with (folder / "results.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["job", "trial", "seed", "estimator", "params", "method", "total_rmse_deg", "heading_rmse_deg",
                    "inclination_rmse_deg", "error", "recording", "device"])
        for k, (rec, est, total, heading, error) in enumerate(rows):
            w.writerow([f"j{k}", "", "", est, "{}", "none", total, heading, 0.1, error, f"data/{rec}.hdf5", "imu"])


def test_compare_across_a_dataset_from_the_command_line(tmp_path, capsys):
    """A batch folder of two filters over four BROAD trials (one failure): the aggregate ranks them, writes its table and
    bar chart; --runs chooses, --component heading reranks, --group adds a group; an unmatched --runs is refused."""
    rows = []
    for k, rec in enumerate(RECS[:4]):
        rows.append((rec, "vqf9d", 1.0 + 0.1 * k, 2.0 + k, ""))
        rows.append((rec, "madgwick", 1.5 + 0.1 * k, 0.5, "") if k < 3 else (rec, "madgwick", "", "", "north_not_identified: ..."))
    _batch(tmp_path / "grid", rows)
    out = tmp_path / "cmp"
    assert main(["-q", "compare", str(tmp_path / "grid"), "--out", str(out), "--group", "mine=1*"]) == 0
    doc = json.loads((out / "compare.json").read_text())
    (agg,) = doc["aggregates"]
    assert [r["label"] for r in agg["runs"]] == ["grid:vqf9d", "grid:madgwick"]
    vqf = agg["runs"][0]
    assert vqf["groups"]["translation"] == {"mean": pytest.approx(1.25), "n": 2} and vqf["groups"]["mine"]["n"] == 2
    assert agg["runs"][1]["failed"] == 1 and agg["common"] == [f"{r}.hdf5" for r in RECS[:3]]
    table = list(csv.DictReader((out / "aggregate.csv").open()))
    assert [r["label"] for r in table] == ["grid:vqf9d", "grid:madgwick"] and float(table[0]["fast_mean_deg"]) == pytest.approx(1.2)
    assert (out / "figures" / "aggregate_given.png").stat().st_size > 20_000
    assert "## Across 4 recordings: as given, total RMSE" in (out / "compare.md").read_text()
    assert main(["compare", str(tmp_path / "grid"), "--component", "heading"]) == 0
    text = capsys.readouterr().out
    assert text.index("| 1 | grid:madgwick |") < text.index("| 2 | grid:vqf9d |")
    assert main(["compare", str(tmp_path / "grid"), "--runs", "*vqf*"]) == 0
    assert "madgwick" not in capsys.readouterr().out
    assert main(["compare", str(tmp_path / "grid"), "--runs", "ekf"]) == 2
    err = capsys.readouterr().err
    assert "no run is named as ['ekf']" in err and "grid:vqf9d" in err and "(--runs PATTERN)" in err
    assert main(["compare", str(tmp_path / "grid"), "--group", "nopattern"]) == 2


def test_the_drawn_envelope_keeps_every_peak_in_time_order_and_breaks_at_holes():
    t = np.arange(50_000) * 0.0035
    e = np.abs(np.sin(t)) + (np.arange(50_000) == 31_337) * 5.0
    te, ee = _envelope(t, e)
    assert len(te) == 3000 and np.all(np.diff(te) >= 0)
    assert ee.max() == e.max() and ee.min() == e.min() and te[np.argmax(ee)] == t[31_337]
    holed = np.concatenate([t[:20_000], t[30_000:] + 10.0])  # an unscored span of 10 s: one break, and only one
    th, eh = _envelope(holed, e[:40_000])
    assert np.isnan(th).sum() == 1 and th[np.flatnonzero(np.isnan(th))[0] - 1] <= holed[19_999] < holed[20_000] <= th[np.flatnonzero(np.isnan(th))[0] + 1]
    assert np.all(np.diff(th[np.isfinite(th)]) >= 0) and np.nanmax(eh) == e[:40_000].max()
    short = _envelope(t[:100], e[:100])  # a short run is drawn as it is
    assert np.array_equal(short[0], t[:100]) and np.array_equal(short[1], e[:100])


def test_a_long_run_name_is_wrapped_between_words_only():
    assert _wrap("VQF = VQF_again_with_a_long_name", 8).split("\n") == ["VQF =", "VQF_", "again_", "with_a_", "long_", "name"]
    assert "".join(_wrap("grid:vqf9d_tauAcc_3.0", 6).split("\n")) == "grid:vqf9d_tauAcc_3.0"


def test_the_component_chooses_the_per_sample_errors_the_paired_test_and_figures_take(tmp_path):
    """A samples file's heading errors, not its total ones, under --component heading: the paired test's difference is
    the difference of the two runs' heading RMS."""
    n = 3000
    t = np.arange(n) / 100.0
    rng = np.random.default_rng(2)
    for name, scale in (("a", 1.0), ("b", 1.5)):
        heading = np.abs(rng.normal(0.0, scale, n))
        with (tmp_path / f"{name}.csv").open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["device", "t_s", "scored", "total_err_deg", "heading_err_deg", "inclination_err_deg"])
            for k in range(n):
                w.writerow(["imu", t[k], 1, 5.0, heading[k], 0.1])
    out = tmp_path / "cmp"
    assert main(["-q", "compare", f"A={tmp_path / 'a.csv'}", f"B={tmp_path / 'b.csv'}", "--component", "heading", "--out", str(out)]) == 0
    doc = json.loads((out / "compare.json").read_text())
    b = doc["recordings"][0]["rows"][1]
    h = {k: np.loadtxt(tmp_path / f"{k}.csv", delimiter=",", skiprows=1, usecols=4) for k in "ab"}
    assert b["test"]["difference_deg"] == pytest.approx(np.sqrt(np.mean(h["b"] ** 2)) - np.sqrt(np.mean(h["a"] ** 2)), abs=1e-9)
    assert doc["component"] == "heading"
    total = tmp_path / "total"
    assert main(["-q", "compare", f"A={tmp_path / 'a.csv'}", f"B={tmp_path / 'b.csv'}", "--out", str(total)]) == 0
    test = json.loads((total / "compare.json").read_text())["recordings"][0]["rows"][1]["test"]
    assert test["difference_deg"] == 0.0 and test["verdict"] == "no difference"  # the total errors are the same 5 deg
