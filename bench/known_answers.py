"""Coverage of imubench's intervals on processes with a known answer (issue 24: intervals that hold what they say).

    python bench/known_answers.py --recordings 1000

Runs imubench.measures.known_answers (the same functions the tests run on 200-300 recordings) on more recordings: the
RMS's moving-block bootstrap, the NEES interval (independent and correlated errors), the paired test's interval
(correlation times of 10 and 50 samples) and the heading drift's interval, each at nominal 95 %, with the
binomial standard error of the measured coverage. Writes bench/results/known_answers.md.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from provenance import write_result

from imubench.measures import known_answers as K

RESULTS = Path(__file__).parent / "results" / "known_answers.md"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--recordings", type=int, default=1000)
    args = ap.parse_args()
    n = args.recordings
    cases = [
        ("RMS, moving-block bootstrap (metrics.bootstrap_rms_ci, 100-sample blocks)", "AR(1), 4,000 samples, correlation 10 samples",
         lambda: K.rms_interval(n)),
        ("NEES (metrics.consistency)", "independent errors, a covariance per sample, 1,000 samples", lambda: K.nees_interval(n, "independent")),
        ("NEES (metrics.consistency)", "AR(1) errors over about 50 samples, 4,000 samples", lambda: K.nees_interval(n, "correlated")),
        ("paired RMS difference (metrics.paired_rms_difference, compare's block)", "AR(1), 3,000 samples, correlation 10 samples",
         lambda: K.paired_interval(n, 10)),
        ("paired RMS difference (metrics.paired_rms_difference, compare's block)", "AR(1), 3,000 samples, correlation 50 samples",
         lambda: K.paired_interval(n, 50)),
        ("heading drift rate (over_time.drift_rate)", "0.3 deg/min under AR(1) noise of 1 deg, 5 s correlation, 10 min at 10 Hz",
         lambda: K.drift_interval(n)),
    ]
    start = time.perf_counter()
    lines = [f"# Coverage on processes with a known answer, {n} recordings each", "",
             f"`python bench/known_answers.py --recordings {n}`: each interval at nominal 95 %, on seeded recordings of a process "
             "whose answer is known (imubench.measures.known_answers; the tests run the same functions on fewer). +- is the binomial "
             "standard error of the measured coverage.", "",
             "| interval | process | held | coverage |", "| --- | --- | --- | --- |"]
    for what, process, run in cases:
        t0 = time.perf_counter()
        c = run()
        se = math.sqrt(c.fraction * (1 - c.fraction) / c.n)
        lines.append(f"| {what} | {process} | {c.hits} of {c.n} | {100 * c.fraction:.1f} % +- {100 * se:.1f} |")
        print(lines[-1], f"({time.perf_counter() - t0:.0f} s)", flush=True)
    lines += ["", f"({time.perf_counter() - start:.0f} s.)"]
    write_result(RESULTS, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
