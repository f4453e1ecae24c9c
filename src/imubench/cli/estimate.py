"""``imubench estimate``: run an attitude estimator on raw IMU data and write its attitude."""

from __future__ import annotations

import argparse
from pathlib import Path

from imubench import estimators, io
from imubench.cli.common import Command, param_arg
from imubench.io.results import check_new_file
from imubench.loading import load_imu


EXAMPLES = """examples:
  imubench estimate data/broad/02_undisturbed_slow_rotation_B.hdf5 --filter vqf9d --out vqf.csv
  imubench estimate imu.csv --filter vqf6d --param tauAcc=2.0 --out attitude.csv
"""


def add_arguments(e: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``estimate`` subcommand's options."""
    e.add_argument("raw", metavar="RAW_IMU_FILE", help="raw IMU CSV, WB-3 CAN log or BROAD HDF5 (FILE#STREAM to pick a stream)")
    e.add_argument("--filter", required=True, metavar="NAME", help=f"one of {', '.join(sorted(estimators.available()))}")
    e.add_argument("--param", action="append", type=param_arg, default=[], metavar="KEY=VALUE", help="estimator parameter")
    e.add_argument("--out", required=True, type=Path, metavar="ATTITUDE.csv", help="output attitude CSV")
    e.add_argument("--force", action="store_true", help="overwrite an existing output file")


def run(args: argparse.Namespace) -> None:
    check_new_file(args.out, overwrite=args.force)
    imu = load_imu(args.raw)[0]  # the raw stream only: a log's other streams are not kept
    attitude = estimators.estimate(imu, args.filter, **dict(args.param))
    del imu  # not needed to write the attitude: a long recording's raw data is freed before the writer forks
    io.write(attitude, args.out, format="attitude-csv", overwrite=args.force)
    if not args.quiet:
        print(f"wrote {len(attitude)} samples of {args.filter} ({attitude.parent} <- {attitude.child}) to {args.out}")


COMMAND = Command(
    "estimate", add_arguments, run,
    help="run an attitude estimator on raw IMU data",
    description="Run an attitude estimator on a raw IMU file and write a generic attitude CSV (t_s,qw,qx,qy,qz) "
        "on the same timestamps.",
    epilog=EXAMPLES,
)
