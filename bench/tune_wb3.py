"""The WB-3 EKF tuned by ``imubench tune`` (issue 25): the grid of examples/tune.toml, or the search of
examples/tune_search.toml.

    python bench/tune_wb3.py            # the grid: trials A-D (two seeds) and BROAD 02 and 07 by physics
    python bench/tune_wb3.py --search   # optuna's TPE: trials A-D (two seeds) and the four BROAD trials by the rig

Runs the tuning into a temporary folder (a local Dask cluster, 2 workers) and writes its report with the wall time
to bench/results/tune_wb3.md (or tune_search_wb3.md, with the search's figures beside it as tune_search_*.png).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
CASES = {
    False: ("tune.toml", "tune_wb3.md", None,
            "16 points (the defaults and a 5 x 3 grid) on 10 recordings, 160 jobs."),
    True: ("tune_search.toml", "tune_search_wb3.md", "tune_search_",
           "the defaults and 24 points of optuna's TPE search on 12 recordings (trials A-D, 2 seeds, against their truth; the four "
           "BROAD trials by the rig of BROAD 02), 300 jobs. The grid on trials A-D and BROAD 02 and 07 by physics: bench/results/tune_wb3.md."),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--search", action="store_true", help="the TPE search of examples/tune_search.toml, not the grid")
    config, result, figures, what = CASES[parser.parse_args().search]
    results = REPO / "bench" / "results"
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "tune"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "imubench", "-q", "tune", str(REPO / "examples" / config), "--out", str(out)],
                       check=True, cwd=REPO)
        wall = time.perf_counter() - start
        report = (out / "tune.md").read_text()
        for png in (out / "figures").glob("tune_*.png") if figures else ():
            shutil.copy(png, results / (figures + png.name.removeprefix("tune_")))
    head = f"`python bench/tune_wb3.py{' --search' if figures else ''}` ({wall:.0f} s on this 2-core machine): `imubench tune examples/{config}`, {what}\n\n"
    text = report.replace("\n\n", "\n\n" + head, 1)
    write_result(results / result, text)
    print(text)


if __name__ == "__main__":
    main()
