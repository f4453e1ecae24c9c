"""The test suite's run time from a fresh clone, as CI runs it, against an earlier commit's (issue 26: "the suite's
run time no longer than today's").

    python bench/suite_time.py [--base 6e1bdee] [--work DIR]

Clones this repository's HEAD and ``--base`` into new folders under ``--work`` and runs, in each, the test command
of its own README (the second shell block) as written: its parts (the venv, the install, the tests) one after the
other, each timed. HEAD's tests are run a second time one test after the other (its command without the options
that spread the tests over the cores). The three runs go one after the other, nothing else running; each row is one
run. Writes bench/results/suite_time.md.
"""

from __future__ import annotations

import argparse
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import REPO, write_result

sys.path.insert(0, str(REPO / "tests"))
from test_docs_run import blocks  # noqa: E402 - the README's blocks as the documentation test reads them

#: pytest's last line: "773 passed, 6 skipped in 459.43s (0:07:39)"
SUMMARY = re.compile(r"(\d+ passed.*?) in ([\d.]+)s")
#: the options of the README's test command that run the tests side by side (pytest-xdist), each with its value
SIDE_BY_SIDE = ("-n", "--dist")


def test_command(tree: Path) -> list[list[str]]:
    """The README's test command (its second shell block, read as the documentation test reads it), as its ``&&`` parts."""
    found = blocks("README.md", tree)
    if len(found) < 2 or len(found[1][1]) != 1:
        sys.exit(f"{tree / 'README.md'}: expected a one-line test command in the second shell block")
    parts: list[list[str]] = [[]]
    for word in found[1][1][0]:
        if word == "&&":
            parts.append([])
        else:
            parts[-1].append(word)
    return parts


def one_after_the_other(tests: list[str]) -> list[str]:
    """The test part of the command without the options (and their values) that spread the tests over the cores."""
    return [w for k, w in enumerate(tests) if w not in SIDE_BY_SIDE and (k == 0 or tests[k - 1] not in SIDE_BY_SIDE)]


def shown(parts: list[list[str]]) -> str:
    return " && ".join(shlex.join(p) for p in parts)


def clone(commit: str, work: Path) -> Path:
    tree = Path(tempfile.mkdtemp(prefix=f"suite-{commit}-", dir=work))
    subprocess.run(["git", "clone", "-q", str(REPO), str(tree)], check=True)
    subprocess.run(["git", "-C", str(tree), "checkout", "-q", commit], check=True)
    return tree


def run_parts(tree: Path, parts: list[list[str]]) -> tuple[list[float], str]:
    """Each part of a command in ``tree``, timed (seconds); and pytest's summary of the last."""
    seconds, out = [], ""
    for part in parts:
        t0 = time.perf_counter()
        done = subprocess.run(part, cwd=tree, capture_output=True, text=True)
        seconds.append(time.perf_counter() - t0)
        out = done.stdout
        if done.returncode != 0:
            sys.exit(f"{tree}: `{shlex.join(part)}` exited {done.returncode}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    found = SUMMARY.findall(out)
    return seconds, found[-1][0] if found else "no pytest summary"


def minutes(s: float) -> str:
    return f"{int(s // 60)} min {s % 60:04.1f} s"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="6e1bdee")
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "imubench-suite-time")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    rows = []
    for label, commit in ((f"{args.base} (the base)", args.base), (f"{head} (this)", head)):
        tree = clone(commit, args.work)
        parts = test_command(tree)
        runs = [parts]
        if commit == head:  # then its tests again, one after the other, in the same clone (installed already)
            runs.append([one_after_the_other(parts[-1])])
        for parts in runs:
            seconds, summary = run_parts(tree, parts)
            rows.append((label, shown(parts), seconds, summary))
            print(label, shown(parts), [round(s, 1) for s in seconds], summary, flush=True)
        shutil.rmtree(tree, ignore_errors=True)
    lines = ["# The test suite's run time from a fresh clone", "",
             "`python bench/suite_time.py`: each commit cloned afresh and its README's test command run as written, its parts timed "
             "(the install: the venv and `pip install -e '.[test]'`); the last row runs this checkout's tests again, one after the other "
             "(`python -m pytest`, in the same clone). One run each, one after the other, nothing else running.", "",
             "| commit | command | install | tests | pytest's summary |", "| --- | --- | --- | --- | --- |"]
    for label, command, seconds, summary in rows:
        install = minutes(sum(seconds[:-1])) if len(seconds) > 1 else "(installed)"
        lines.append(f"| {label} | `{command}` | {install} | {minutes(seconds[-1])} | {summary} |")
    write_result(args.out / "suite_time.md", "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
