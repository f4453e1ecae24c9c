"""``imubench paper``: the paper end to end (:func:`imubench.experiments.paper.paper`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from imubench.cli.common import Command

EXAMPLES = """examples:
  imubench paper --out out/paper                       # rig and fast method, one seed (about 30 s)
  imubench paper --out out/paper-ga --method both      # the paper's GA+DTW beside the fast method
  imubench paper --out out/paper-5 --seeds 5 --force
  imubench paper --out out/paper-100 --wb3-rate 100    # the WB-3 at 100 Hz
"""


def add_arguments(pp: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``paper`` subcommand's options."""
    pp.add_argument("--out", type=Path, default=Path("out/paper"), metavar="DIR", help="output folder (default out/paper)")
    pp.add_argument("--method", choices=("fast", "ga-dtw", "both"), default="fast", help="synchronisation and alignment (default fast)")
    pp.add_argument("--seeds", type=int, default=1, metavar="N", help="seeds per trial (default 1); a seed is a rig")
    pp.add_argument("--wb3-rate", type=float, default=200.0, metavar="HZ",
                    help="the WB-3's sample rate, 200 or 100 Hz (the paper ran both; default 200)")
    pp.add_argument("--force", action="store_true", help="write into an existing, non-empty folder")


def run(args: argparse.Namespace) -> None:
    from rich.console import Console

    from imubench.experiments.paper import paper

    console = Console(stderr=True, quiet=args.quiet)
    with console.status("imubench paper") as status:
        doc = paper(args.out, args.method, args.seeds, wb3_rate_hz=args.wb3_rate, overwrite=args.force,
                    progress=lambda text: status.update(f"imubench paper: {text}"))
    if not args.quiet:
        print((args.out / "tables.md").read_text())
        print(f"wrote {args.out}/report.md, tables.md, tables.csv, results.json and figures (experiment {doc['settings']['runtime_s']:.1f} s)")


COMMAND = Command(
    "paper", add_arguments, run,
    help="the paper end to end: trials A-D, tables, figures, report",
    description="Simulate trials A-D, run the WB-3 EKF and the InertiaCube3 model, calibrate each rig (seed) on its "
        "trial B and score every trial with it, beside the fitted methods, and write the paper's Tables III-VI (Markdown, "
        "CSV, JSON) with 95 % bootstrap intervals beside the true errors and the paper's, figures (PNG, PDF) and report.md.",
    epilog=EXAMPLES,
)
