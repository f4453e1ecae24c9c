"""``imubench batch``: a grid of jobs on Dask (:func:`imubench.experiments.batch.run_batch`)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from imubench.cli.common import EXIT_FAILED, Command, stop_on_sigterm

EXAMPLES = """examples:
  imubench batch grid.toml --out out/grid                     # a local Dask cluster with 2 workers
  imubench batch grid.toml --out out/grid --scheduler tcp://10.0.0.5:8786
  imubench batch --dataset data/broad --filter vqf9d --filter wb3 --method none --mask movement --out out/broad
  imubench compare out/broad                                  # then: each run over the dataset, BROAD's group means
config (see imubench.experiments.batch):
  trials = ["A", "C"]                 # simulated trials, with their seeds
  seeds = 2
  recordings = ["session1", "sim/B"]  # and/or recording folders (relative to the config file)
  estimators = ["wb3", "vqf9d"]
  methods = ["truth", "fast"]
  [params]
  wb3 = [{acc_var_floor_g2 = 1e-4}, {acc_var_floor_g2 = 1e-2}]
"""


def add_arguments(bp: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``batch`` subcommand's options."""
    bp.add_argument("config", type=Path, nargs="?", metavar="CONFIG.toml", help="the grid (or --dataset)")
    bp.add_argument("--dataset", type=Path, metavar="DIR", help="instead of a grid: every recording in DIR (recording folders, "
                    "BROAD .hdf5 and RepoIMU .csv trials), scored by each --filter and --method")
    bp.add_argument("--filter", dest="estimators", action="append", default=[], metavar="NAME",
                    help="with --dataset: an estimator to run (repeat for more)")
    bp.add_argument("--method", dest="methods", action="append", default=[], metavar="NAME",
                    help="with --dataset: an alignment method (repeat for more; default fast)")
    bp.add_argument("--mask", default="", metavar="NAME", help="with --dataset: score only this mask's samples (BROAD's movement)")
    bp.add_argument("--out", type=Path, default=Path("out/batch"), metavar="DIR", help="results folder (default out/batch)")
    bp.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (default: a local cluster)")
    bp.add_argument("--workers", type=int, default=2, help="local cluster workers (default 2)")
    bp.add_argument("--force", action="store_true", help="run every job again (an earlier run's job files are replaced), "
                    "and run a grid larger than imubench.experiments.batch.MAX_JOBS")


def on_dask(args: argparse.Namespace, label: str, call: Callable[..., dict[str, Any]]) -> dict[str, Any] | None:
    """``call(config, out, scheduler=, workers=, force=, progress=)`` (:func:`imubench.experiments.batch.run_batch`, or
    ``imubench tune``'s) with a progress bar and SIGTERM taken as Ctrl-C; None when interrupted (said, with how to
    resume: the finished jobs are kept)."""
    from rich.progress import Progress

    from imubench.experiments.batch import BatchInterrupted

    stop_on_sigterm()
    try:
        with Progress(disable=args.quiet, transient=True) as bar:
            task = bar.add_task(label, total=None)
            return call(args.config, args.out, scheduler=args.scheduler, workers=args.workers, force=args.force,
                        progress=lambda done, total: bar.update(task, completed=done, total=total))
    except BatchInterrupted as stop:
        r = stop.result
        print(f"imubench: interrupted: {r['run']} job(s) finished, {r['skipped']} done before; they are kept in {args.out} "
              "(rerun the same command to finish the rest)", file=sys.stderr)
        return None
    except KeyboardInterrupt:  # between the runs of jobs (starting the cluster, a search asking its next points)
        print(f"imubench: interrupted; the jobs finished so far are kept in {args.out} (rerun the same command to go on)",
              file=sys.stderr)
        return None


def run(args: argparse.Namespace) -> int:
    from imubench.core.errors import ImubenchError
    from imubench.experiments.batch import dataset_jobs, run_batch, run_jobs

    if (args.config is None) == (args.dataset is None):
        raise ImubenchError("expected a grid CONFIG.toml or --dataset DIR (one of them)")
    if args.dataset is None and (args.estimators or args.methods or args.mask):
        raise ImubenchError("--filter, --method and --mask go with --dataset; a grid names them in its CONFIG.toml")
    call = run_batch
    if args.dataset is not None:
        if not args.estimators:
            raise ImubenchError("--dataset: name the estimators to run (--filter NAME, repeat for more)")
        jobs = dataset_jobs(args.dataset, args.estimators, args.methods or ["fast"], mask=args.mask)

        def call(config, out, *, force, **options):  # the dataset's jobs in place of a grid file's
            return run_jobs(jobs, out, force=force, **options)
    result = on_dask(args, "imubench batch", call)
    if result is None:
        return 130
    if not args.quiet:
        print(f"{result['jobs']} jobs: {result['run']} run, {result['skipped']} skipped (done before), {result['failed']} failed; "
              f"results in {args.out}/results.csv and results.parquet")
    if result["failed"]:
        print(f"imubench: {result['failed']} job(s) failed: their errors are in {args.out}/results.csv (column error)", file=sys.stderr)
        return EXIT_FAILED
    return 0

COMMAND = Command(
    "batch", add_arguments, run,
    help="run a grid of jobs on Dask",
    description="Run a grid of (simulated trials x seeds, or recording folders) x estimators x parameters x methods "
        "as independent jobs on Dask and write one results table (CSV and Parquet, a row per scored device). Finished "
        "jobs are skipped when rerun; a failing job is recorded and the others finish.",
    epilog=EXAMPLES,
)
