"""The documents' figures that are not rendered from the result files yet: two tables of docs/sync.md, held cell by cell
against their result files' tables; and what every result file must say (the run that wrote it) and measure (the
coverage of the intervals imubench prints as 95 %).

Every other documented figure is rendered from its result file (bench/passages.py, bench/figures_of.py; cogapp) and
tests/test_rendered_docs.py holds that rendering again changes nothing."""

import re
from decimal import ROUND_HALF_DOWN, ROUND_HALF_UP, Decimal

import pytest
from conftest import REPO

RESULTS = REPO / "bench" / "results"


def _quotes(quoted, measured):
    """Whether the document's figures ``quoted`` are the result file's printed ``measured``, each rounded to the digits
    the document writes (0.0545 -> 0.055; a printed tie such as -1.125 may be written either way), one for one."""
    def rounded(m, digits, how):
        return float(Decimal(m).quantize(Decimal(1).scaleb(-digits), rounding=how))

    return len(quoted) == len(measured) and all(
        float(q) in {rounded(m, len(q.split(".")[1]) if "." in q else 0, how) for how in (ROUND_HALF_UP, ROUND_HALF_DOWN)}
        for q, m in zip(quoted, measured))


NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?")


def _table(path, after):
    """The rows (lists of cells) of the first markdown table after the words ``after`` in ``path``."""
    text = (REPO / path).read_text()
    assert after in text, f"{path}: no {after!r}"
    lines = text.split(after, 1)[1].splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("| "))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("| "):
            break
        rows.append([cell.strip().strip("*") for cell in line.strip().strip("|").split(" | ")])
    return rows


def _validity_rows():
    """docs/sync.md's validity table against sync_validity.md's totals (the roll / pitch / yaw in brackets left out)."""
    names = {"GA+DTW": "ga-dtw", "paper-style (along the warp)": "warped", "paper-style": "warped"}
    measured = {(r[0], r[1]): [n for c in r[2:] for n in NUMBER.findall(re.sub(r"\([^)]*\)", "", c))]
                for r in _table(RESULTS / "sync_validity.md", "Negative: the score")}
    for row in _table("docs/sync.md", "Validity, `python bench/sync_validity.py --seeds 5`"):
        yield f"{row[0]}, {row[1]}", [n for c in row[2:] for n in NUMBER.findall(c)], measured[(row[0], names.get(row[1], row[1]))]


def _physics_rows():
    """docs/sync.md's table of physics and the rig against the truth against sync_physics.md's two tables."""
    fits = {(r[0], r[1]): [NUMBER.findall(c) for c in r[2:4]] for r in _table(RESULTS / "sync_physics.md", "(nominal 68 % offset and world, 61 % body).")}
    rigs = {(r[0], r[1]): [NUMBER.findall(c) for c in r[2:4]] for r in _table(RESULTS / "sync_physics.md", "## Rig calibration")}
    for row in _table("docs/sync.md", "RMSE, mean of |.| over the seeds (the mean signed gap in brackets):"):
        trial = row[0]
        (phys, fast), (vphys, vfast) = fits[(trial, "wb3")], fits[(trial, "vqf9d")]
        if trial == "B":  # the calibration trial: no rig
            expected = [*phys, *fast, vphys[0], vfast[0]]
        else:
            rig, vrig, (ic3, ic3_fast) = rigs[(trial, "wb3")][0], rigs[(trial, "vqf9d")][0], rigs[(trial, "InertiaCube3 model")]
            expected = [*phys, *rig, *fast, vphys[0], vrig[0], vfast[0], *ic3, *ic3_fast]
        yield f"trial {trial}", [n for c in row[1:] for n in NUMBER.findall(c)], expected


@pytest.mark.parametrize("table", [_validity_rows, _physics_rows], ids=["sync validity", "physics and the rig"])
def test_a_documented_table_is_its_result_files(table):
    rows = list(table())
    assert len(rows) >= 4
    for what, quoted, measured in rows:
        assert _quotes(quoted, measured), f"{what}: the document says {quoted}, the result file {measured}"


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
