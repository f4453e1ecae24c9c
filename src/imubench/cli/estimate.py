"""``imubench estimate``: run an attitude estimator on raw IMU data and write its attitude."""

from __future__ import annotations

import argparse
from pathlib import Path

from imubench import estimators, io
from imubench.cli.common import Command, add_mag_units_argument, param_arg
from imubench.io.parallel import ahead
from imubench.io.results import check_new_file
from imubench.pipeline import load_imu

EXAMPLES = """examples:
  imubench estimate data/broad/02_undisturbed_slow_rotation_B.hdf5 --filter vqf9d --out vqf.csv
  imubench estimate imu.csv --filter vqf6d --param tauAcc=2.0 --out attitude.csv
  imubench estimate imu.csv --filter wb3 --out attitude.tum      # a TUM trajectory (evo reads it)
  imubench estimate imu.csv --filter wb3 --frame enu --out attitude.tum   # its earth frame as an ENU reference's
"""

#: What --out writes, by its suffix.
OUT_FORMATS = {".csv": "attitude-csv", ".tum": "tum", ".txt": "tum"}


def add_arguments(e: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``estimate`` subcommand's options."""
    e.add_argument("raw", metavar="RAW_IMU_FILE", help="raw IMU CSV, WB-3 CAN log or BROAD HDF5 (FILE#STREAM to pick a stream)")
    e.add_argument("--filter", required=True, metavar="NAME", help=f"one of {', '.join(sorted(estimators.available()))}")
    e.add_argument("--param", action="append", type=param_arg, default=[], metavar="KEY=VALUE", help="estimator parameter")
    e.add_argument("--out", required=True, type=Path, metavar="ATTITUDE.csv|.tum",
                   help="output: an attitude CSV (.csv) or a TUM trajectory (.tum, .txt; positions zero)")
    e.add_argument("--frame", choices=("enu", "ned", "nwu"), metavar="enu|ned|nwu",
                   help="write the attitude in this earth frame convention (the same up and north, other axes), renaming its "
                        "parent frame (wb3ekf_nwu -> wb3ekf_enu): for a tool that reads no frame names, such as evo")
    e.add_argument("--force", action="store_true", help="overwrite an existing output file")
    add_mag_units_argument(e)


def run(args: argparse.Namespace) -> None:
    from imubench.core.errors import ImubenchError

    check_new_file(args.out, overwrite=args.force)
    fmt = OUT_FORMATS.get(args.out.suffix.lower())
    if fmt is None:
        raise ImubenchError(f"--out: expected a file name ending in {', '.join(OUT_FORMATS)}, got {args.out.name}")
    estimators.get(args.filter)  # an unknown name is said before the file is read
    # the raw stream only (a log's other streams are not kept), read by a second process where the file is long, while
    # the estimator is set up here (its kernels loaded, or compiled on the first run)
    reading = ahead(lambda: load_imu(args.raw, mag_units=args.mag_units)[0], io.split_stream(args.raw)[0], what=f"reading {args.raw}")
    try:
        estimators.warm(args.filter)
    finally:
        imu = reading()
    attitude = estimators.estimate(imu, args.filter, **dict(args.param))
    if args.frame is not None:
        attitude = attitude.in_convention(args.frame)
    del imu  # not needed to write the attitude: a long recording's raw data is freed before the writer forks
    io.write(attitude, args.out, format=fmt, overwrite=args.force)
    if not args.quiet:
        print(f"wrote {len(attitude)} samples of {args.filter} ({attitude.parent} <- {attitude.child}) to {args.out}")


COMMAND = Command(
    "estimate", add_arguments, run,
    help="run an attitude estimator on raw IMU data",
    description="Run an attitude estimator on a raw IMU file and write its attitude on the same timestamps: a generic "
        "attitude CSV (t_s,qw,qx,qy,qz) or, for a .tum file, a TUM trajectory.",
    epilog=EXAMPLES,
)
