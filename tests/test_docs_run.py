"""Every command block of the README and the tutorial runs as written, in order, from a clean folder
(issue 16), the main job (``imubench paper``; its run time: bench/results/speed_table.md) and the batch grid included: only the set-up
lines (CI runs them) and the hardware block are left out. What the documents say of the outputs is held
by tests/test_doc_figures.py (the tutorial's figures) and tests/test_paper.py (the README's table)."""

import re
import shlex
from pathlib import Path

import pytest

from imubench.cli.main import main

REPO = Path(__file__).resolve().parents[1]


def blocks(doc: str, repo: Path = REPO) -> list[tuple[str, list[list[str]]]]:
    """Each ``sh`` block of ``doc`` (in the checkout ``repo``): its name and its commands, split as a shell does."""
    text = (repo / doc).read_text()
    out = []
    for k, block in enumerate(re.findall(r"```sh\n(.+?)\n```", text, flags=re.S)):
        joined = block.replace("\\\n", " ")
        # a comment starts at a # that begins a word, as in a shell (FILE#STREAM is one word)
        commands = [shlex.split(re.sub(r"(^|\s)#.*$", "", line)) for line in joined.splitlines()]
        out.append((f"{doc}#{k}", [c for c in commands if c]))
    return out


def not_run(commands: list[list[str]]) -> str | None:
    """Why a block is not run here (set-up lines, hardware), or None (bench/same_outputs.py leaves out the same)."""
    if any("pip" in " ".join(c) or c[0] != "imubench" for c in commands):
        return "set-up commands (the README's first lines; CI runs them)"
    if any(c[1] in ("record", "emulate") for c in commands):
        return "needs a CAN bus or an InertiaCube3 (docs/hardware.md)"
    return None


def _marks(commands: list[list[str]]):
    return [pytest.mark.skip(reason=not_run(commands))] if not_run(commands) else []


def _cases() -> list:
    """Every block of the README, then of the tutorial; a tutorial block that is a README block word for word (the
    batch grid) is that one, run there once."""
    readme = blocks("README.md")
    seen = [commands for _, commands in readme]
    cases = [pytest.param("README.md", commands, id=name, marks=_marks(commands)) for name, commands in readme]
    for name, commands in blocks("docs/tutorial.md"):
        marks = [pytest.mark.skip(reason="the README's block, word for word: run there")] if commands in seen else _marks(commands)
        cases.append(pytest.param("docs/tutorial.md", commands, id=name, marks=marks))
    return cases


CASES = _cases()


@pytest.fixture(scope="module")
def workdirs(tmp_path_factory):
    dirs = {}
    for doc in ("README.md", "docs/tutorial.md"):
        d = tmp_path_factory.mktemp(doc.replace("/", "_"))
        for name in ("examples", "data"):
            (d / name).symlink_to(REPO / name)
        dirs[doc] = d
    return dirs


#: The options whose value is a file or folder the command writes.
WRITES = ("--out", "--json", "--plot", "--samples")


def _written(argv: list[str]) -> list[Path]:
    return [Path(argv[k + 1]) for k, a in enumerate(argv[:-1]) if a in WRITES]


@pytest.mark.parametrize(("doc", "commands"), CASES)
def test_the_block_runs_as_written(doc, commands, workdirs, monkeypatch):
    """Each command exits 0 and writes what it says it writes: every --out, --json, --plot and --samples path exists
    and is not empty, a JSON result parses and every device it scored is ok (a documented command shows a score)."""
    import json

    monkeypatch.chdir(workdirs[doc])
    for argv in commands:
        assert main(["-q", *argv[1:]]) == 0, " ".join(argv)
        for path in _written(argv):
            assert path.exists(), f"{' '.join(argv)}: wrote no {path}"
            assert (any(path.iterdir()) if path.is_dir() else path.stat().st_size > 0), f"{' '.join(argv)}: {path} is empty"
            if path.suffix == ".json" and path.is_file():
                doc_ = json.loads(path.read_text())
                statuses = {name: d.get("status") for name, d in (doc_.get("devices") or {}).items() if isinstance(d, dict)}
                assert all(s in (None, "ok") for s in statuses.values()), f"{' '.join(argv)}: {statuses}"
