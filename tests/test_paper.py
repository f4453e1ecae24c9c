"""`imubench paper`: the tables, figures and report of the paper's experiment in the virtual lab."""

import csv
import json

import pytest

from imubench.cli.main import main


@pytest.fixture(scope="module")
def paper_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "out"
    assert main(["-q", "paper", "--out", str(out), "--method", "fast", "--seeds", "1"]) == 0
    return out


def test_paper_writes_tables_figures_and_report(paper_out):
    names = {p.name for p in paper_out.iterdir()}
    assert {"tables.md", "tables.csv", "results.json", "report.md"} <= names
    for stem in ("fig06_sample_intervals", "fig10_trial_b_roll_pitch", "fig11_trial_c_roll", "fig_error_over_time", "fig_clocks"):
        assert f"{stem}.png" in names and f"{stem}.pdf" in names and (paper_out / f"{stem}.png").stat().st_size > 10_000
    rows = list(csv.DictReader((paper_out / "tables.csv").open()))
    assert len(rows) == 2 * 4 * 2 * 4  # scorings (rig, fast) x trials x devices x axes (roll, pitch, yaw, total)
    for r in rows:
        if r["rms_deg"] and r["scoring"] == "rig":
            assert float(r["ci95_low_deg"]) <= float(r["rms_deg"]) <= float(r["ci95_high_deg"])
    # a fitted alignment of a single-axis trial leaves roll, pitch and yaw undefined: never printed as numbers
    undefined = {(r["trial"], r["device"]) for r in rows if r["scoring"] == "fast" and r["axis"] != "total" and not r["rms_deg"]}
    assert {t for t, _ in undefined} == {"A", "C", "D"}
    assert all(r["rms_deg"] for r in rows if r["scoring"] == "rig")  # the rig's rotations define them
    report = (paper_out / "report.md").read_text()
    assert "Table V" in report and "![" in report and "imubench" in report
    assert "What each way of scoring hides" in report and "Where the virtual lab differs from the paper" in report


def test_paper_shows_the_papers_qualitative_result(paper_out):
    tables = json.loads((paper_out / "results.json").read_text())["tables"]["rig"]
    for trial in ("A", "B", "C"):  # the dynamic trials
        for key in ("total_rmse_deg", "true_total_rmse_deg"):
            assert tables[trial]["WB-3"][key] < tables[trial]["InertiaCube3"][key], (trial, key)


def test_the_rig_scores_near_the_truth_and_the_fit_below_it(paper_out):
    tables = json.loads((paper_out / "results.json").read_text())["tables"]
    for trial in ("A", "B", "C", "D"):
        wb3 = tables["rig"][trial]["WB-3"]
        # README: the WB-3 with a rig 0.009-0.011 deg from the truth (mean over 20 seeds, bench/sync_physics.py); one seed within 2x
        assert abs(wb3["total_rmse_deg"] - wb3["true_total_rmse_deg"]) < 0.022, trial
        fast = tables["fast"][trial]["WB-3"]
        assert fast["total_rmse_deg"] < fast["true_total_rmse_deg"] - 0.3, trial  # the fit absorbs the EKF's mean error


def test_paper_refuses_a_rate_the_paper_did_not_use(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path / "p"), "--wb3-rate", "150"]) == 2
    err = capsys.readouterr().err
    assert "wb3_rate_hz must be one of the paper's rates" in err and err.rstrip().endswith("(--wb3-rate)")


def test_paper_refuses_to_overwrite(paper_out, capsys):
    assert main(["paper", "--out", str(paper_out)]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err


def test_results_json_names_its_axes(paper_out):
    doc = json.loads((paper_out / "results.json").read_text())
    assert doc["schema_version"] == 5
    cell = doc["tables"]["rig"]["B"]["WB-3"]
    assert set(cell["rms_deg"]) == set(cell["true_rms_deg"]) == set(cell["ci95_deg"]) == {"roll", "pitch", "yaw"}
    lo, hi = cell["ci95_deg"]["yaw"]
    assert lo <= cell["rms_deg"]["yaw"] <= hi
    assert doc["paper_tables_deg"]["C/WB-3"] == {"roll": 2.22, "pitch": 0.63, "yaw": 1.8}
    rows = list(csv.DictReader((paper_out / "tables.csv").open()))
    yaw = next(r for r in rows if (r["scoring"], r["trial"], r["device"], r["axis"]) == ("rig", "B", "WB-3", "yaw"))
    assert float(yaw["rms_deg"]) == pytest.approx(cell["rms_deg"]["yaw"], abs=1e-4)


def test_the_coverage_line_counts_the_cells_that_hold_what_they_say(paper_out):
    """The counts printed beside the tables are the cells' own (a recount from results.json): the rig's 95 %
    intervals that hold the simulation's true error, and the fitted scores, printed as lower bounds without an
    interval, that are at or below it. Whether they hold what they say at their nominal rate is not something one
    seed can say: bench/interval_coverage.py measures it over 20 seeds."""
    doc = json.loads((paper_out / "results.json").read_text())
    cov = doc["interval_coverage"]
    assert set(cov) == set(doc["tables"]) == {"rig", "fast"}
    for scoring, c in cov.items():
        cells = [doc["tables"][scoring][t][d] for t in doc["tables"][scoring] for d in doc["tables"][scoring][t]]
        pairs = [(c_["total_rmse_deg"], c_["true_total_rmse_deg"], c_["total_ci95_deg"]) for c_ in cells]
        pairs += [(c_["rms_deg"][a], c_["true_rms_deg"][a], c_["ci95_deg"] and c_["ci95_deg"][a])
                  for c_ in cells if c_["rms_deg"] for a in ("roll", "pitch", "yaw")]
        assert c["cells"] == len(pairs) and {c_["reads_as"] for c_ in cells} == {c["reads_as"]}
        if scoring == "rig":
            assert c["reads_as"] == "device error" and all(ci is not None for _, _, ci in pairs)
            assert c["covered"] == sum(lo <= true <= hi for _, true, (lo, hi) in pairs)
        else:
            assert c["reads_as"] == "lower bound" and all(ci is None for _, _, ci in pairs)
            assert c["bounded"] == sum(score <= true for score, true, _ in pairs)
    text = (paper_out / "tables.md").read_text()
    assert f"rig (absolute) {cov['rig']['covered']} of {cov['rig']['cells']} cells" in text
    assert f"fast (fitted) {cov['fast']['bounded']} of {cov['fast']['cells']} cells" in text
    rows = list(csv.DictReader((paper_out / "tables.csv").open()))
    assert {bool(r["ci95_low_deg"]) for r in rows if r["scoring"] == "fast"} == {False}
    assert "| WB-3 | fast (fitted): a lower bound | 1." in text


def test_the_readmes_trial_c_table_is_what_the_main_job_prints(paper_out):
    """The README quotes trial C's rows of tables.md (its main job: imubench paper, fast, one seed): a change of the
    code that moves them fails here until the README says the new figures."""
    from conftest import REPO

    readme = (REPO / "README.md").read_text()
    quoted = [line for line in readme.splitlines() if line.startswith(("| WB-3 |", "| InertiaCube3 |"))]
    section = (paper_out / "tables.md").read_text().split("## Table V: trial C")[1].split("\n## ")[0]
    printed = [line for line in section.splitlines() if line.startswith(("| WB-3 |", "| InertiaCube3 |"))]
    assert len(quoted) == 8 and quoted == printed
    # and the sentence under it says the same rows: the fitted and the true WB-3 totals, the rig's distance from the truth
    from conftest import documented

    total = {line.split(" | ")[1]: line.rstrip(" |").split(" | ")[-1].split(" [")[0] for line in printed if line.startswith("| WB-3 |")}
    total = {k: float(v) for k, v in total.items() if k != "paper"}
    fitted, _ = documented("docs/results.md", r"fitted score of the WB-3 is under half its true error \(([\d.]+) against [\d.]+ deg\)")
    true, _ = documented("docs/results.md", r"fitted score of the WB-3 is under half its true error \([\d.]+ against ([\d.]+) deg\)")
    within, half = documented("docs/results.md", r"where the rig's is within ([\d.]+) deg of it")
    assert (fitted, true) == (total["fast (fitted): a lower bound"], total["true"]) and fitted < true / 2
    assert abs(total["rig (absolute)"] - total["true"]) <= within + half
