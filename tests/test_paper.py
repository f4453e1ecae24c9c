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
    assert len(rows) == 4 * 2 * 3  # trials x devices x axes
    for r in rows:
        assert float(r["ci95_low_deg"]) <= float(r["rms_deg"]) <= float(r["ci95_high_deg"])
    report = (paper_out / "report.md").read_text()
    assert "Table V" in report and "![" in report and "imubench" in report


def test_paper_shows_the_papers_qualitative_result(paper_out):
    tables = json.loads((paper_out / "results.json").read_text())["tables"]["fast"]
    for trial in ("A", "B", "C"):  # the dynamic trials
        for key in ("rms_deg", "true_rms_deg"):
            wb3 = sum(tables[trial]["WB-3"][key])
            ic3 = sum(tables[trial]["InertiaCube3"][key])
            assert wb3 < ic3, (trial, key, wb3, ic3)


def test_paper_refuses_to_overwrite(paper_out, capsys):
    assert main(["paper", "--out", str(paper_out)]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
