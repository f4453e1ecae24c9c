"""What every result file must say (the run that wrote it) and measure (the coverage of the intervals imubench prints
as 95 %). The documents' figures are rendered from the result files (bench/passages.py, bench/figures_of.py; cogapp):
tests/test_rendered_docs.py holds that rendering again changes nothing."""

import re

import pytest
from conftest import REPO

RESULTS = REPO / "bench" / "results"


PROVENANCE = re.compile(r"^(?:- row \d+: )?(?:Written by `(?:python|\S+/python) (bench/\w+\.py)[^`]*` on \d{4}-\d\d-\d\d \d\d:\d\d UTC at commit "
                        r"([0-9a-f]{7,40})|Provenance recovered from git \(this file predates recorded provenance\): `(?:python|\S+/python) "
                        r"(bench/\w+\.py)[^`]*`, committed in ([0-9a-f]{7,40}) on \d{4}-\d\d-\d\d)", re.M)


@pytest.mark.parametrize("result", sorted(p.name for p in RESULTS.glob("*.md")))
def test_every_result_file_says_which_run_wrote_it(result):
    """A result file ends with the command that wrote it, its commit and machine (bench/provenance.py), or, for a
    file older than that line, the same recovered from git, saying so; the command's script exists, and the commit
    is in this repository's history (where it has the whole history)."""
    import subprocess

    text = (RESULTS / result).read_text()
    found = [(m.group(1) or m.group(3), m.group(2) or m.group(4)) for m in PROVENANCE.finditer(text)]
    assert found, f"bench/results/{result}: no provenance line (bench/provenance.write_result writes one)"
    history = (REPO / ".git").exists() and subprocess.run(
        ["git", "rev-parse", "--is-shallow-repository"], cwd=REPO, capture_output=True, text=True).stdout.strip() == "false"
    for script, commit in found:
        assert (REPO / script).is_file(), f"bench/results/{result}: its command runs {script}, which does not exist"
        if history:  # a shallow clone lacks the older commits
            known = subprocess.run(["git", "cat-file", "-e", f"{commit}^{{commit}}"], cwd=REPO, capture_output=True).returncode == 0
            assert known, f"bench/results/{result}: commit {commit} is not in this repository's history"


def test_the_measured_coverage_of_every_95_percent_interval_is_near_95():
    """The intervals that imubench prints as 95 % intervals hold the truth at 90-99 % in their benchmarks' last runs:
    the paper tables' rig cells over 20 seeds (bench/interval_coverage.py) and every known-answer process
    (bench/known_answers.py). A rerun that measures worse fails here until the interval, or the claim, is mended."""
    text = (RESULTS / "interval_coverage.md").read_text()
    rig = re.search(r"\| rig \(absolute\) \| \d+% of (\d+) \| (\d+)% of \d+ \|", text)
    assert rig and int(rig.group(1)) >= 20 * 16 and 90 <= int(rig.group(2)) <= 99, rig and rig.groups()
    known = re.findall(r"\| \d+ of (\d+) \| ([\d.]+) % \+- [\d.]+ \|", (RESULTS / "known_answers.md").read_text())
    assert len(known) == 6 and all(int(n) >= 1000 and 90.0 <= float(c) <= 99.0 for n, c in known), known
