"""Where a result file in bench/results came from: the command that wrote it, when, at which commit, on what.

Every benchmark script writes its result files through :func:`write_result`, which ends the text with one
line (:func:`footer`)::

    Written by `python bench/real_validity.py` on 2026-12-18 07:40 UTC at commit ae9ed53 (with local changes),
    on Linux x86_64, 2 cores (AMD EPYC 7B13), 23.5 GiB, Python 3.12.3, numpy 2.3.5, imubench 0.9.0.

A document quoting a figure can then say exactly which run it comes from; ``tests/test_doc_results.py``
checks that every result file has such a line and that its script exists. Files written before this line
existed carry one recovered from git instead (``Provenance recovered from git``), which says so.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: how the line starts, as tests/test_doc_results.py looks for it
WRITTEN_BY = "Written by `"
RECOVERED = "Provenance recovered from git"


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _memory_gib() -> str:
    try:
        return f"{os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES') / 2**30:.1f} GiB"
    except (ValueError, OSError, AttributeError):
        return "unknown memory"


def command(argv: list[str] | None = None) -> str:
    """The command line as a user types it from the repository: ``python bench/NAME.py ARGS``."""
    argv = list(sys.argv if argv is None else argv)
    script = Path(argv[0]).resolve()
    try:
        name = script.relative_to(REPO).as_posix()
    except ValueError:
        name = argv[0]
    return " ".join(["python", name, *argv[1:]])


def footer(argv: list[str] | None = None) -> str:
    """One line: the command, the UTC time, the commit (and whether the code had local changes) and the machine."""
    from importlib.metadata import PackageNotFoundError, version

    def installed(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "not installed"

    commit = _git("rev-parse", "--short", "HEAD")
    # the code that makes results (not the results themselves: a run writes them before its footer says where it came from)
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", "src", ":(glob)bench/*.py", "sim_models", "pyproject.toml")
    at = f"at commit {commit}" + (" (with local changes)" if dirty else "") if commit else "outside a git checkout"
    when = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    machine = (f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores ({_cpu()}), {_memory_gib()}, "
               f"Python {platform.python_version()}, numpy {installed('numpy')}, imubench {installed('imubench')}")
    return f"{WRITTEN_BY}{command(argv)}` on {when} {at}, on {machine}."


def write_result(path: Path, text: str) -> None:
    """Write a Markdown result file, ending it with :func:`footer`. A path inside the repository is written relative to
    it (``data/broad/02_....hdf5``, not this machine's ``/home/.../data/broad/...``): a result says what was run, not where."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = text.replace(REPO.as_posix() + "/", "")
    path.write_text(text.rstrip("\n") + "\n\n" + footer() + "\n")
