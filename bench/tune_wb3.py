"""The WB-3 EKF tuned over the virtual lab's trials A-D (two seeds) and BROAD 02 and 07 (issue 25).

    python bench/tune_wb3.py

Runs ``imubench tune examples/tune.toml`` into a temporary folder (a local Dask cluster, 2 workers) and writes
its report with the wall time to bench/results/tune_wb3.md.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "bench" / "results" / "tune_wb3.md"


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "tune"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "imubench", "-q", "tune", str(REPO / "examples" / "tune.toml"), "--out", str(out)],
                       check=True, cwd=REPO)
        wall = time.perf_counter() - start
        report = (out / "tune.md").read_text()
    head = (f"`python bench/tune_wb3.py` ({wall:.0f} s on this 2-core machine): `imubench tune examples/tune.toml`, "
            "16 points (the defaults and a 5 x 3 grid) on 10 recordings, 160 jobs.\n\n")
    text = report.replace("\n\n", "\n\n" + head, 1)
    RESULTS.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
