"""The documents' figures that are written from the result files (``[[[cog ]]]`` blocks, bench/figures_of.py) are what
rendering them again writes: a benchmark re-run, or a change of how a figure is written, fails here until the documents
are rendered again (``python -m cogapp -r -I bench README.md docs/*.md``)."""

import subprocess
import sys

from conftest import REPO

DOCUMENTS = ["README.md", *sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md"))]


def test_rendering_the_documents_again_changes_nothing():
    rendered = [d for d in DOCUMENTS if "[[[cog" in (REPO / d).read_text()]
    assert {"docs/results.md", "docs/sync.md"} <= set(rendered)  # the README keeps its few figures in regex claims
    run = subprocess.run([sys.executable, "-m", "cogapp", "--check", "-I", "bench", *rendered], cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_a_changed_figure_is_caught(tmp_path):
    """The check is not vacuous: a rendered figure edited by hand fails it."""
    import shutil

    doc = tmp_path / "results.md"
    shutil.copy(REPO / "docs" / "results.md", doc)
    text = doc.read_text()
    start = text.index("[[[cog")
    end = text.index("[[[end]]]", start)
    block = text[start:end]
    changed = block.replace("silently", "quietly", 1)
    assert changed != block
    doc.write_text(text[:start] + changed + text[end:])
    run = subprocess.run([sys.executable, "-m", "cogapp", "--check", "-I", str(REPO / "bench"), str(doc)], capture_output=True, text=True)
    assert run.returncode != 0
