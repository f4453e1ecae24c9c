"""``imubench tune``: an estimator's parameters searched over recordings (:func:`imubench.experiments.tune.run_tune`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from imubench.cli.common import Command

EXAMPLES = """examples:
  imubench tune examples/tune.toml --out out/tune     # grid over trials A-D (2 seeds) and the BROAD recordings
config (see imubench.experiments.tune):
  estimator = "wb3"
  trials = ["A", "B", "C", "D"]      # scored against their truth
  seeds = 2
  recordings = ["../data/broad/02_undisturbed_slow_rotation_B.hdf5"]   # scored by `method` (default physics)
  [grid]
  acc_var_floor_g2 = [1e-4, 1e-3, 1e-2]
"""


def add_arguments(p: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``tune`` subcommand's options."""
    p.add_argument("config", type=Path, metavar="CONFIG.toml", help="the estimator, its grid and the recordings")
    p.add_argument("--out", type=Path, default=Path("out/tune"), metavar="DIR",
                   help="results folder (default out/tune); an earlier run's is resumed: its finished jobs are skipped")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=int, default=2, help="local cluster workers (default 2)")
    p.add_argument("--force", action="store_true", help="run every job again, and run a grid larger than imubench.experiments.batch.MAX_JOBS")


def run(args: argparse.Namespace) -> int:
    from imubench.cli.batch import on_dask
    from imubench.experiments.tune import markdown, run_tune

    result = on_dask(args, "imubench tune", run_tune)
    if result is None:
        return 130
    if not args.quiet:
        print(markdown(result), end="")
        print(f"{result['jobs']} jobs: {result['run']} run, {result['skipped']} skipped (done before), {result['failed']} failed; "
              f"tune.md, tune.json and figures/ in {args.out}", file=sys.stderr)
    return 0

COMMAND = Command(
    "tune", add_arguments, run,
    help="search an estimator's parameters over recordings (TAGP)",
    description="Run every point of a parameter grid (and the estimator's defaults) on simulated trials (scored against "
        "their truth) and recordings (scored by physics, a rig, or a fitted method, marked as such), as resumable batch "
        "jobs on Dask; report each recording's best point, the trial-agnostic good parameters (TAGP: the least mean "
        "error over all recordings) with their error on each, the region within margin_deg of the optimum, and a figure "
        "of the error against each parameter.",
    epilog=EXAMPLES,
)
