"""``imubench calibrate``: measure a rig on a rotation-rich recording (:func:`imubench.pipeline.evaluation.calibrate`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from imubench.cli.common import EXIT_FAILED, Command, add_recording_arguments
from imubench.io.results import check_new_file, write_json
from imubench.pipeline import RIG_TOLERANCE_DEG, calibrate, load_session

EXAMPLES = """examples:
  imubench simulate B --out sim/B --seed 3 && imubench calibrate sim/B --out rig.json
  imubench simulate C --out sim/C --seed 3 && imubench score sim/C --filter wb3 --rig rig.json
  imubench calibrate --reference 'data/broad/02_undisturbed_slow_rotation_B.hdf5#optical' \\
      --device imu='data/broad/02_undisturbed_slow_rotation_B.hdf5#imu' --reference-delay broad --out broad_rig.json
"""


def add_arguments(c: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``calibrate`` subcommand's options."""
    add_recording_arguments(c, "calibrate", folder_help="a recording folder of the rig with raw IMU data (manifest.json)",
                            device_help="a raw IMU device of the rig (repeatable)")
    c.add_argument("--out", required=True, type=Path, metavar="RIG.json", help="the rig file to write")
    c.add_argument("--force", action="store_true", help="overwrite an existing rig file")
    c.add_argument("--accept-weak", action="store_true",
                   help="write a rig whose north, vertical or q_body this recording does not identify to the tolerance (a single-axis or "
                        "translation recording): the rig keeps their 1-sigma, and every score with it carries it")
    c.add_argument("--tolerance", type=float, default=RIG_TOLERANCE_DEG, metavar="DEG",
                   help=f"the largest 1-sigma (degrees) of north, the vertical and q_body a rig is written with (default {RIG_TOLERANCE_DEG:g})")


def run(args: argparse.Namespace) -> int:
    check_new_file(args.out, overwrite=args.force)
    session = load_session(args.folder, reference=args.reference, devices=args.device, raw=True, only=args.only,
                           allow_outside=args.allow_outside, reference_delay_s=args.reference_delay, mag_units=args.mag_units)
    rig = calibrate(session, tolerance_deg=args.tolerance)
    if rig.weak and not args.accept_weak:
        print("imubench: this recording does not identify the rig to the tolerance: " + "; ".join(rig.weak)
              + f"; no rig written (calibrate on a rotation-rich, undisturbed recording, or keep these 1-sigmas with --accept-weak; "
              f"exit status {EXIT_FAILED})", file=sys.stderr)
        return EXIT_FAILED
    write_json(rig.as_dict(), args.out, overwrite=args.force)
    if not args.quiet:
        doc = rig.as_dict()
        print(f"rig of {args.folder or args.reference}: north {doc['north_heading_deg']:.2f} deg (+-{rig.north_deg:.2f}) from +x, dip {doc['dip_deg']:.2f} deg, "
              f"field {float(np.linalg.norm(rig.field_world_uT)):.2f} uT")
        for name, d in rig.devices.items():
            flags = rig.diagnostics.get(name, {}).get("flags", [])
            print(f"  {name}: q_body {np.round(d.q_body, 5).tolist()} (+-{d.body_deg:.2f} deg, {d.method})"
                  + "".join(f"\n    {f}" for f in flags))
        for w in rig.weak:
            print(f"  weak (accepted): {w}")
        print(f"wrote {args.out}")
    return 0


COMMAND = Command(
    "calibrate", add_arguments, run,
    help="calibrate a rig on a free-rotation recording",
    description="Measure a rig's rotations and field on a rotation-rich recording (trial B) by physics: each raw "
        "device's q_body, the field (north, dip) in the reference world; an attitude-only device's q_body with q_world from "
        "the rig's north. `imubench score DIR --rig RIG.json` then scores the rig's other recordings fitting only the clock.",
    epilog=EXAMPLES,
)
