"""How often the paper tables' numbers hold what they say, over many seeds (issues 16 and 24).

    python bench/interval_coverage.py --seeds 20
    python bench/interval_coverage.py --seeds 5 --method both    # GA+DTW and the paper-style rows too

Runs ``imubench paper``'s experiment (trials A-D, the rig calibrated on each seed's trial B, the fitted
methods) for each seed, and counts per way of scoring the cells (trial x device x roll/pitch/yaw/total, where
defined) that hold what the table says of them (report.paper.reads_as): a rig cell's one-seed 95 %
block-bootstrap interval holds the simulation's true error (and the same at nominal 90 and 99 %); a fitted
cell, printed as a lower bound, is at or below the true error. Writes bench/results/interval_coverage.md
(interval_coverage_both.md with ``--method both``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from provenance import write_result

RESULTS = Path(__file__).parent / "results" / "interval_coverage.md"
LEVELS = (0.90, 0.95, 0.99)


def main() -> None:
    from imubench.experiments.paper import interval_hits, run_paper, run_summary
    from imubench.report.paper import DEVICES, FITTED_METHODS, SCORINGS, TRIALS, reads_as, scorings

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--method", choices=("fast", "both"), default="fast", help="the fitted methods run, as `imubench paper --method`")
    args = ap.parse_args()
    start = time.perf_counter()
    methods = FITTED_METHODS if args.method == "both" else ("fast",)
    runs = run_paper(methods, args.seeds)
    shown = scorings(methods)
    absolute = [m for m in shown if reads_as(m) == "device error"]
    bounds = [m for m in shown if reads_as(m) == "lower bound"]
    hits: dict[str, dict[float, list[bool]]] = {m: {level: [] for level in LEVELS} for m in absolute}
    held: dict[str, dict[str, list[bool]]] = {m: {"total": [], "axes": []} for m in bounds}
    for seed in range(args.seeds):
        mine = [r for r in runs if r.seed == seed]
        for t in TRIALS:
            for d in DEVICES:
                for m in absolute:
                    for level, inside in interval_hits(mine, t, d, m, LEVELS).items():
                        hits[m][level] += inside
                for m in bounds:
                    c = run_summary(mine, t, d, m)
                    held[m]["total"].append(c["total_rmse_deg"] <= c["true_total_rmse_deg"])
                    if c["rms_deg"] is not None:
                        held[m]["axes"] += [a <= b for a, b in zip(c["rms_deg"], c["true_rms_deg"])]
    wall = time.perf_counter() - start

    def share(values: list[bool]) -> str:
        return f"{np.mean(values):.0%} of {len(values)}" if values else "-"

    command = "python bench/interval_coverage.py --seeds " + str(args.seeds) + (" --method both" if args.method == "both" else "")
    lines = [f"# What the paper tables' numbers hold, {args.seeds} seeds", "",
             f"`{command}`: {wall:.0f} s on this machine. Per seed, each cell of `imubench paper --seeds 1"
             f"{' --method both' if args.method == 'both' else ''}` against the simulation's true error.", "",
             "**The rig's 95 % intervals** (a moving-block bootstrap of that seed's scored samples, each draw under one of the "
             "alignments drawn from its uncertainty) hold the true error in:", "",
             "| scoring | " + " | ".join(f"nominal {round(level * 100)} %" for level in LEVELS) + " |",
             "| --- | " + " | ".join("---" for _ in LEVELS) + " |"]
    for m in absolute:
        lines.append(f"| {SCORINGS[m]} | " + " | ".join(share(hits[m][level]) for level in LEVELS) + " |")
    lines += ["", "(The tables print the 95 % ones; the others are the same bootstrap's quantiles at that level.)", "",
              "**A fitted score is printed as a lower bound, without an interval**: the fit absorbs the device's mean error "
              "and lag, so no interval of the device's error can be built from it. The true error is at or above it in:", "",
              "| scoring | total | roll, pitch, yaw (where defined) |", "| --- | --- | --- |"]
    for m in bounds:
        lines.append(f"| {SCORINGS[m]} | {share(held[m]['total'])} | {share(held[m]['axes'])} |")
    text = "\n".join(lines) + "\n"
    out = RESULTS.with_name("interval_coverage_both.md") if args.method == "both" else RESULTS
    write_result(out, text)
    print(text)


if __name__ == "__main__":
    main()
