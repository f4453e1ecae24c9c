"""The documents' figures that are written from the result files (``[[[cog ]]]`` blocks, bench/figures_of.py) are what
rendering them again writes: a benchmark re-run, or a change of how a figure is written, fails here until the documents
are rendered again (``python -m cogapp -r -I bench README.md docs/*.md``)."""

import re
import subprocess
import sys

import pytest

from conftest import REPO

DOCUMENTS = ["README.md", *sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md"))]


def test_rendering_the_documents_again_changes_nothing():
    rendered = [d for d in DOCUMENTS if "[[[cog" in (REPO / d).read_text()]
    assert {"README.md", "docs/results.md", "docs/sync.md", "docs/tutorial.md"} <= set(rendered)
    run = subprocess.run([sys.executable, "-m", "cogapp", "--check", "-I", "bench", *rendered], cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_a_changed_figure_is_caught(tmp_path):
    """The check is not vacuous: a rendered figure edited by hand fails it."""
    import shutil

    doc = tmp_path / "results.md"
    shutil.copy(REPO / "docs" / "results.md", doc)
    text = doc.read_text()
    start = text.index("[[[cog import figures_of as f; cog.outl(f.real_validity_paragraph())")
    end = text.index("[[[end]]]", start)
    block = text[start:end]
    changed = block.replace("silently", "quietly", 1)
    assert changed != block
    doc.write_text(text[:start] + changed + text[end:])
    run = subprocess.run([sys.executable, "-m", "cogapp", "--check", "-I", str(REPO / "bench"), str(doc)], capture_output=True, text=True)
    assert run.returncode != 0


PASSAGE = re.compile(r'<!-- \[\[\[cog import figures_of as f; cog\.out\(f\.passage\("([^"]+)"\)\) \]\]\] -->')


def test_every_passage_is_rendered_once_and_every_rendered_passage_exists():
    sys.path.insert(0, str(REPO / "bench"))
    from passages import PASSAGES

    used = [name for d in DOCUMENTS for name in PASSAGE.findall((REPO / d).read_text())]
    assert sorted(used) == sorted(PASSAGES)  # none twice, none missing, none left over
    assert len(used) >= 40


def test_a_passage_takes_its_figures_from_its_result_file_rounded_as_it_says(tmp_path, monkeypatch):
    """A re-run benchmark that moves a figure moves the passage (and so fails the check above until rendered); words its
    result file no longer holds are an error, not a stale figure."""
    sys.path.insert(0, str(REPO / "bench"))
    import figures_of

    import shutil

    shutil.copytree(REPO / "bench" / "results", tmp_path, dirs_exist_ok=True)
    text = (REPO / "bench" / "results" / "interval_coverage.md").read_text()
    old = re.search(r"\| rig \(absolute\) \| (\d+)% of (\d+) \| (\d+)% of \d+ \|", text)
    assert old is not None
    (tmp_path / "interval_coverage.md").write_text(text.replace(old.group(0), f"| rig (absolute) | 91% of {old.group(2)} | 93% of {old.group(2)} |", 1))
    monkeypatch.setattr(figures_of, "RESULTS", tmp_path)
    readme = figures_of.passage("README-1")
    assert "the\ntrue error on 93 % of the rig's cells (at nominal 90 and 99 %: 91 and" in readme
    (tmp_path / "interval_coverage.md").write_text("nothing")
    with pytest.raises(ValueError, match="no longer has"):
        figures_of.passage("README-1")
    assert figures_of._figure("0.0545", ".3f") == "0.055" and figures_of._figure("4000", ",.0f") == "4,000"
    assert figures_of._figure("-0.004", "+.2f") == "-0.00" and figures_of._figure("1.25", "+.1f") == "+1.3"
