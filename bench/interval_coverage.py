"""How often the paper tables' 95 % intervals hold the true error, over many seeds (issue 16).

    python bench/interval_coverage.py --seeds 20

Runs ``imubench paper``'s experiment (trials A-D, the rig calibrated on each seed's trial B, the fast
method) for each seed, and counts, per way of scoring, the cells (trial x device x roll/pitch/yaw/total,
where defined) whose one-seed 95 % block-bootstrap interval holds the simulation's true error, and the
same at nominal 90 and 99 %. A fitted scoring's intervals are intervals of its own score (report.paper.interval_of):
for it, also how often they hold that score's estimand (the same method against a perfect reference,
report.paper.fitted_estimand) and how often the true error is at or above their lower end.
Writes bench/results/interval_coverage.md.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).parent / "results" / "interval_coverage.md"
LEVELS = (0.90, 0.95, 0.99)


def main() -> None:
    from imubench.report.paper import (DEVICES, SCORINGS, TRIALS, fitted_estimand, interval_coverage, interval_hits, interval_of,
                                       run_paper, run_summary, scorings)

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20)
    args = ap.parse_args()
    start = time.perf_counter()
    runs = run_paper(("fast",), args.seeds)
    shown = scorings(("fast",))
    total = {m: {"covered": 0, "bounded": 0, "cells": 0} for m in shown}
    hits: dict[str, dict[float, list[bool]]] = {m: {level: [] for level in LEVELS} for m in shown}
    fitted = [m for m in shown if interval_of(m) == "fitted score"]
    own: dict[str, dict[float, list[bool]]] = {m: {level: [] for level in LEVELS} for m in fitted}
    for seed in range(args.seeds):
        mine = [r for r in runs if r.seed == seed]
        summary = {m: {t: {d: run_summary(mine, t, d, m) for d in DEVICES} for t in TRIALS} for m in shown}
        for m, c in interval_coverage(summary, shown).items():
            for key in total[m]:
                total[m][key] += c[key]
        for m in shown:
            for t in TRIALS:
                for d in DEVICES:
                    for level, inside in interval_hits(mine, t, d, m, LEVELS).items():
                        hits[m][level] += inside
                    if m in fitted:
                        estimand = fitted_estimand(mine, t, d, m)
                        for level, inside in interval_hits(mine, t, d, m, LEVELS, truth=estimand).items():
                            own[m][level] += inside
    wall = time.perf_counter() - start
    lines = [f"# Coverage of the paper tables' 95 % intervals, {args.seeds} seeds", "",
             f"`python bench/interval_coverage.py --seeds {args.seeds}`: {wall:.0f} s on this machine. Per seed, each cell's "
             "interval (a moving-block bootstrap of that seed's scored samples, each draw under one of the alignments drawn "
             "from its uncertainty) against the simulation's true error.", "",
             "| scoring | cells | true error inside | coverage |", "| --- | --- | --- | --- |"]
    for m, c in total.items():
        lines.append(f"| {SCORINGS[m]} | {c['cells']} | {c['covered']} | {c['covered'] / c['cells']:.0%} |")
    lines += ["", "The same intervals at other nominal levels (the bootstrap's quantiles at that level; 95 % as above):", "",
              "| scoring | " + " | ".join(f"nominal {round(level * 100)} %" for level in LEVELS) + " |",
              "| --- | " + " | ".join("---" for _ in LEVELS) + " |"]
    for m in shown:
        lines.append(f"| {SCORINGS[m]} | " + " | ".join(f"{np.mean(hits[m][level]):.0%} of {len(hits[m][level])}" for level in LEVELS) + " |")
    lines += ["", "A fitted scoring's intervals are intervals of its own score, not of the device's error (a fit absorbs the "
              "device's mean error and lag). How often they hold that score's estimand (the same method scoring the same "
              "recording against a perfect reference, the L-frame's true attitude at the Vicon's stamps), and how often the "
              "device's true error is at or above their lower end (the fitted score as a lower bound):", "",
              "| scoring | " + " | ".join(f"own estimand, nominal {round(level * 100)} %" for level in LEVELS)
              + " | true error at or above the lower end (95 %) |",
              "| --- | " + " | ".join("---" for _ in LEVELS) + " | --- |"]
    for m in fitted:
        lines.append(f"| {SCORINGS[m]} | " + " | ".join(f"{np.mean(own[m][level]):.0%} of {len(own[m][level])}" for level in LEVELS)
                     + f" | {total[m]['bounded'] / total[m]['cells']:.0%} of {total[m]['cells']} |")
    text = "\n".join(lines) + "\n"
    RESULTS.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
