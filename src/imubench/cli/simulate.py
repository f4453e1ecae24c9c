"""``imubench simulate``: a trial of the virtual lab as a recording folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from imubench.cli.common import Command
from imubench.core.errors import ImubenchError
from imubench.io.manifest import NAME as MANIFEST
from imubench.io.results import check_new_folder

EXAMPLES = """examples:
  imubench simulate A --out sim/A                  # trial A with seed 0
  imubench simulate B --out sim/B-7 --seed 7
  imubench simulate C --out sim/C --set wb3.mounting=[1,0,0,0] --set vicon.occlusion_rate_hz=0.2
  imubench simulate my_trial.toml --out sim/mine   # your own trial file
  imubench simulate --list
"""


def add_arguments(s: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``simulate`` subcommand's options."""
    s.add_argument("trial", nargs="?", metavar="TRIAL", help="a built-in trial (A, B, C, D, ...) or a trial .toml file")
    s.add_argument("--out", type=Path, metavar="DIR", help="the recording folder to write")
    s.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a setting, e.g. wb3.rate_hz=100")
    s.add_argument("--list", action="store_true", help="list the built-in trials and exit")
    s.add_argument("--force", action="store_true", help="write into an existing, non-empty folder")


def run(args: argparse.Namespace) -> None:
    from imubench.sim import builtin_trials, load_trial, parse_overrides, write_trial

    if args.list:
        for name in builtin_trials():
            print(f"{name:10s} {load_trial(name).description}")
        return
    if args.trial is None or args.out is None:
        raise ImubenchError("simulate needs a TRIAL and --out DIR (or --list)")
    check_new_folder(args.out, overwrite=args.force, marker=MANIFEST)
    trial = load_trial(args.trial, parse_overrides(args.set))
    out = write_trial(trial, args.seed, args.out, overwrite=args.force)
    if not args.quiet:
        print(f"wrote trial {trial.name} (seed {args.seed}, {trial.duration_s:g} s) to {out}")


COMMAND = Command(
    "simulate", add_arguments, run,
    help="simulate a trial in the virtual lab",
    description="Simulate a trial of the MuJoCo virtual lab and write a recording folder: Vicon CSV, WB-3 CAN log, "
        "InertiaCube3 log, manifest.json, truth.json and truth.h5 (docs/formats.md). The same seed gives the same files.",
    epilog=EXAMPLES,
)
