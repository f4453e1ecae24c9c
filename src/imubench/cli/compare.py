"""``imubench compare``: saved results side by side, with a paired test (:mod:`imubench.report.compare`)."""

from __future__ import annotations

import argparse
import glob
import math
import sys
from pathlib import Path

from imubench.cli.common import Command
from imubench.core.errors import ImubenchError
from imubench.io.results import check_new_folder

EXAMPLES = """examples:
  imubench score sim/B --filter wb3 --method fast --json wb3.json --samples wb3.csv
  imubench score sim/B --filter vqf9d --method fast --json vqf.json --samples vqf.csv
  imubench compare wb3.json vqf.json --out out/compare     # tables (md, csv, tex, json), a figure per recording
  imubench compare EKF=runs/a.json VQF=runs/b.json out/grid  # labelled runs, and a batch folder's rows
  imubench compare 'VQF=out/*/vqf.json' 'EKF=out/*/wb3.json' --component heading  # one run per label over every recording:
                                                             # its mean, median, BROAD's group means, a ranking
  imubench compare out/grid --runs 'grid:vqf*' --group pendulum='*pendulum*'   # some runs; groups of one's own
"""


def add_arguments(p: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``compare`` subcommand's options."""
    p.add_argument("inputs", nargs="+", metavar="[LABEL=]RESULT",
                   help="a score JSON (imubench score --json; with its --samples file, which it names), a samples file (.csv, "
                   ".parquet) or a batch output folder; a glob is expanded; LABEL= names the run")
    p.add_argument("--out", type=Path, metavar="DIR", help="write compare.md, compare.csv, compare.tex, compare.json and "
                   "figures/<recording>.png|pdf here")
    p.add_argument("--margin", type=float, default=0.05, metavar="DEG",
                   help="the paired test says \"no difference\" when its interval lies inside +-DEG (default 0.05)")
    p.add_argument("--level", type=float, default=0.95, help="the paired test's interval level (default 0.95)")
    p.add_argument("--runs", action="append", default=[], metavar="PATTERN",
                   help="compare only the runs whose name matches this shell pattern (repeat for more; default: every run)")
    p.add_argument("--component", choices=("total", "heading", "inclination"), default="total",
                   help="the error the paired tests, the figures, the aggregate across recordings and its ranking are on "
                   "(BROAD's split; default total; the tables show all three)")
    p.add_argument("--group", action="append", default=[], metavar="NAME=PATTERN",
                   help="a group of recordings of one's own for the aggregate: those whose name matches the shell PATTERN "
                   "(repeat; BROAD's groups come from its trials' names)")
    p.add_argument("--force", action="store_true", help="replace an earlier comparison's folder DIR")


def _inputs(specs: list[str]) -> list[tuple[str | None, Path]]:
    out: list[tuple[str | None, Path]] = []
    for spec in specs:
        label, sep, rest = spec.partition("=")
        label, path = (label, rest) if sep and label and not Path(spec).exists() else (None, spec)
        matches = sorted(glob.glob(path)) if any(c in path for c in "*?[") else [path]
        if not matches:
            raise ImubenchError(f"the pattern {path!r} matches no file")
        out += [(label or None, Path(m)) for m in matches]  # a label names the run on every recording a pattern matches
    return out


def _groups(specs: list[str]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for spec in specs:
        name, sep, pattern = spec.partition("=")
        if not (sep and name.strip() and pattern.strip()):
            raise ImubenchError(f"--group {spec!r}: expected NAME=PATTERN (a group's name and a shell pattern on recordings' names)")
        out.setdefault(name.strip(), []).append(pattern.strip())
    return out


def run(args: argparse.Namespace) -> int:
    from imubench.report.compare import compare, load_runs, markdown, select_runs, write_outputs

    if not (math.isfinite(args.margin) and args.margin >= 0):
        raise ImubenchError(f"--margin: expected a non-negative number of degrees, got {args.margin}")
    if not 0.5 <= args.level < 1:
        raise ImubenchError(f"--level: expected a level in [0.5, 1), got {args.level}")
    if args.out is not None:
        check_new_folder(args.out, overwrite=args.force, marker="compare.json")
    groups = _groups(args.group)
    runs = select_runs(load_runs(_inputs(args.inputs), component=args.component), args.runs)
    doc = compare(runs, margin_deg=args.margin, level=args.level, component=args.component, groups=groups)
    figures = write_outputs(doc, runs, args.out, overwrite=args.force) if args.out is not None else []
    if args.quiet:
        return 0
    print(markdown(doc))
    if args.out is not None:
        print(f"wrote compare.md, compare.csv, compare.tex, compare.json and {len(figures)} figure files to {args.out}", file=sys.stderr)
    return 0


COMMAND = Command(
    "compare", add_arguments, run,
    help="put saved results side by side, with a paired test",
    description="Read saved scores (score JSONs and their --samples files, samples files, batch folders) and write one table "
        "per recording: the total error's statistics (evo's rmse, mean, median, std, min, max, sse and the p95), the relative "
        "errors and the heading drift, fitted and absolute scores apart; each run with per-sample errors is tested against the "
        "first of its kind by a paired moving-block bootstrap of the difference of their RMS errors. Across recordings, each run's "
        "RMSE is aggregated (mean, median, BROAD's group means) and ranked, each run tested against the first over the recordings "
        "both scored.",
    epilog=EXAMPLES,
)
