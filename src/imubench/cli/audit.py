"""``imubench audit``: a dataset's own synchronisation and alignment against physics (:func:`imubench.sync.audit.audit`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from imubench import io
from imubench.cli.common import Command
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.io.results import check_new_file

EXAMPLES = """examples:
  imubench audit data/broad --out out/audit      # BROAD's optical stream is 1/240 s early: its first finding
"""


def add_arguments(au: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``audit`` subcommand's options."""
    au.add_argument("files", nargs="+", metavar="FILE|DIR", help="recordings in BROAD's HDF5 layout (a folder: its *.hdf5 and *.h5)")
    au.add_argument("--earth", choices=("enu", "ned", "nwu"), default="enu", help="the earth convention the dataset's world claims "
                    "(default enu, BROAD's)")
    au.add_argument("--out", type=Path, metavar="DIR", help="write audit.json, audit.csv, audit.md and the figure here")
    au.add_argument("--force", action="store_true", help="overwrite the files of an earlier audit in DIR")


def run(args: argparse.Namespace) -> int:
    from imubench.pipeline import audit

    if args.out is not None:
        if args.out.exists() and not args.out.is_dir():
            raise ImubenchError("--out: expected a folder, found a file", source=args.out)
        args.out.mkdir(parents=True, exist_ok=True)
        for name in ("audit.json", "audit.csv", "audit.md", "audit.png", "audit.pdf"):
            check_new_file(args.out / name, overwrite=args.force)
    recordings, attribution = [], []
    paths = [p for f in map(Path, args.files) for p in (sorted([*f.glob("*.hdf5"), *f.glob("*.h5")]) if f.is_dir() else [f])]
    if not paths:
        raise ImubenchError(f"no *.hdf5 or *.h5 recording in {', '.join(args.files)}")
    for path in paths:
        recording = io.read(path)
        text = recording.metadata.get("attribution")
        if text and text not in attribution:
            attribution.append(text)
        if set(recording.streams) != {"imu", "optical"}:
            raise ImubenchError("expected a recording in BROAD's layout (streams imu and optical)", source=path)
        recordings.append((Path(path).stem, recording.pick(AttitudeSeries, "optical"), recording.pick(ImuSeries, "imu")))
    result = audit(recordings, convention=args.earth)
    if args.out is not None:
        from imubench.report import audit as audit_report

        audit_report.write(result, args.out, overwrite=args.force)
    if not args.quiet:
        from imubench.report.audit import markdown

        print(markdown(result), end="")
        for text in attribution:
            print(f"Data: {text}")
        if args.out is not None:
            print(f"wrote audit.json, audit.csv, audit.md, audit.png and audit.pdf to {args.out}")
    return 0


COMMAND = Command(
    "audit", add_arguments, run,
    help="audit a dataset's own synchronisation and alignment against physics",
    description="For recordings that a dataset ships already synchronised and aligned (BROAD's layout: the optical "
        "attitude on the IMU's time base, in the IMU's frame, in an ENU world), measure by physics from the raw gyro, "
        "accelerometer and magnetometer the clock offset and drift, q_body and north, each with its 1-sigma, and report "
        "per recording how far the dataset's claim (offset 0, no drift, q_body identity, north along the convention's) "
        "is from it: a table, audit.json, audit.csv, audit.md and a figure (audit.png, audit.pdf).",
    epilog=EXAMPLES,
)
