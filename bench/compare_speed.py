"""How long `imubench compare` takes on 32 runs of real recordings, whole process (issue 40).

Run: python bench/compare_speed.py [--repeat 3] [--out bench/results]

Four filters (VQF 9D and 6D, Madgwick, the WB-3 EKF), each scored two ways (the dataset's alignment, ``none``; the fast
method, ``fast``) over BROAD's movement mask on four shipped trials (02, 07, 10, 30), with their samples files: 32 runs,
and the absolute runs the fast ones carry. Then `imubench compare` of all of them, labelled by filter and method (one run
per label over the four trials), timed as a whole process (best of ``--repeat``): the tables alone, and with
``--out`` (the tables, a figure per recording and the aggregate's bar charts, PNG and PDF). Writes compare_speed.md.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
FILTERS = ("vqf9d", "vqf6d", "madgwick", "wb3")
METHODS = ("none", "fast")
TRIALS = ("02", "07", "10", "30")
EXE = [sys.executable, "-m", "imubench"]


def _timed(args: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([*EXE, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        inputs = []
        for trial in TRIALS:
            path = next((REPO / "data" / "broad").glob(f"{trial}_*.hdf5"))
            for name in FILTERS:
                for method in METHODS:
                    stem = work / trial / f"{name}_{method}"
                    stem.parent.mkdir(exist_ok=True)
                    subprocess.run([*EXE, "-q", "score", "--reference", f"{path}#optical", "--device", f"imu={path}#imu", "--filter",
                                    name, "--method", method, "--mask", "movement", "--json", f"{stem}.json", "--samples",
                                    f"{stem}.csv"], check=True)
                    inputs.append(f"{name}-{method}={stem}.json")
        tables = _timed(["-q", "compare", *inputs], args.repeat)
        everything = _timed(["-q", "compare", *inputs, "--out", str(work / "cmp"), "--force"], args.repeat)
        figures = len(list((work / "cmp" / "figures").glob("*.png")))
    text = "\n".join([
        "# `imubench compare` on 32 runs", "", "`python bench/compare_speed.py`. " + __doc__.split("\n\n")[2].replace("\n", " "), "",
        "| command | whole process, best of " + str(args.repeat) + " | goal |", "| --- | --- | --- |",
        f"| `imubench compare` of {len(inputs)} score JSONs with their samples (the tables) | {tables:.2f} s | well under 10 s |",
        f"| the same with `--out` ({figures} PNG figures, each also as PDF) | {everything:.2f} s | - |", "",
        "Data: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0."])
    write_result(args.out / "compare_speed.md", text)
    print(text)


if __name__ == "__main__":
    main()
