"""Every command block of the README and the tutorial runs as written, in order, from a clean folder
(issue 16): the set-up lines and the hardware block are left out, the slow blocks (the paper job,
batch grids) are marked slow."""

import re
import shlex
from pathlib import Path

import pytest

from imubench.cli.main import main

REPO = Path(__file__).resolve().parents[1]


def blocks(doc: str) -> list[tuple[str, list[list[str]]]]:
    text = (REPO / doc).read_text()
    out = []
    for k, block in enumerate(re.findall(r"```sh\n(.+?)\n```", text, flags=re.S)):
        joined = block.replace("\\\n", " ")
        # a comment starts at a # that begins a word, as in a shell (FILE#STREAM is one word)
        commands = [shlex.split(re.sub(r"(^|\s)#.*$", "", line)) for line in joined.splitlines()]
        out.append((f"{doc}#{k}", [c for c in commands if c]))
    return out


def _marks(commands: list[list[str]]):
    if any("pip" in " ".join(c) or c[0] != "imubench" for c in commands):
        return [pytest.mark.skip(reason="set-up commands (the README's first lines; CI runs them)")]
    if any(c[1] in ("record", "emulate") for c in commands):
        return [pytest.mark.skip(reason="needs a CAN bus or an InertiaCube3 (docs/hardware.md)")]
    if any(c[1] in ("paper", "batch") for c in commands):
        return [pytest.mark.slow]
    return []


CASES = [pytest.param(doc, commands, id=name, marks=_marks(commands)) for d in ("README.md", "docs/tutorial.md")
         for name, commands in blocks(d) for doc in (d,)]


@pytest.fixture(scope="module")
def workdirs(tmp_path_factory):
    dirs = {}
    for doc in ("README.md", "docs/tutorial.md"):
        d = tmp_path_factory.mktemp(doc.replace("/", "_"))
        for name in ("examples", "data"):
            (d / name).symlink_to(REPO / name)
        dirs[doc] = d
    return dirs


@pytest.mark.parametrize(("doc", "commands"), CASES)
def test_the_block_runs_as_written(doc, commands, workdirs, monkeypatch):
    monkeypatch.chdir(workdirs[doc])
    for argv in commands:
        assert main(["-q", *argv[1:]]) == 0, " ".join(argv)
