"""Start-up time of the command line (issue 15): a process that only prints help, and one that scores.

    python bench/startup.py [--repeat 5]

Measures, in fresh processes: ``imubench --help``, ``imubench score --help``, ``python -c "import
imubench.cli.main"`` and ``python -X importtime`` of it (the heaviest imports), and a whole
``imubench score`` of the shipped examples (``--align none``). Writes bench/results/startup.md.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "startup.md"


def wall(cmd: list[str], repeat: int) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(cmd, cwd=REPO, capture_output=True, check=True)
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    exe = [sys.executable, "-m", "imubench.cli.main"]
    cases = {
        "imubench --help": [*exe, "--help"],
        "imubench score --help": [*exe, "score", "--help"],
        "import imubench.cli.main": [sys.executable, "-c", "import imubench.cli.main"],
        "imubench score examples (--align none, 2 devices, 8 s)": [*exe, "-q", "score", "--reference", "examples/vicon.csv",
                                                                 "--device", "wb3=examples/wb3.csv", "--device", "ic3=examples/ic3.csv",
                                                                 "--align", "none"],
    }
    rows = []
    for name, cmd in cases.items():
        best, median = wall(cmd, args.repeat)
        rows.append(f"| {name} | {best:.2f} | {median:.2f} |")
    trace = subprocess.run([sys.executable, "-X", "importtime", "-c", "import imubench.cli.main"], cwd=REPO, capture_output=True,
                           text=True).stderr
    imports = []
    for line in trace.splitlines():
        m = re.match(r"import time:\s+(\d+) \|\s+(\d+) \|(\s*)(\S+)", line)
        if m and not m.group(4).startswith(("imubench", "_")) and m.group(4).count(".") <= 2:  # the libraries it pulls in
            imports.append((int(m.group(2)) / 1e6, m.group(4)))
    heavy = sorted(imports, reverse=True)[:8]
    text = "\n".join(["# Start-up time", "", f"`python bench/startup.py --repeat {args.repeat}` (seconds, fresh processes; best "
                      "and median):", "", "| process | best | median |", "| --- | --- | --- |", *rows, "",
                      "The heaviest libraries `import imubench.cli.main` pulls in (cumulative import time, seconds, one process):", "",
                      "| module | s |", "| --- | --- |", *(f"| {n} | {t:.3f} |" for t, n in heavy)]) + "\n"
    write_result(RESULTS, text)
    print(text)


if __name__ == "__main__":
    main()
