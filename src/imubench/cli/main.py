"""``imubench``: score attitude estimates against motion capture.

Exit status: 0 success; 2 bad input or arguments (one line on stderr naming the file,
the line or sample, and what was expected); 3 a result was written but is not a score: an
alignment failed its acceptance test (``score``) or a job failed (``batch``); 1 an unexpected
internal error.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from imubench import __version__, estimators, io, markers
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.evaluate import METHODS, AlignOptions, calibrate, evaluate
from imubench.io.manifest import NAME as MANIFEST
from imubench.io.results import check_new_file, check_new_folder, json_text, write_columns, write_json
from imubench.loading import load_alignments, load_imu, load_rig, load_session, reference_delay
from imubench.score import DEFAULT_MAX_INTERVAL_S, ScoreResult, per_sample_errors

#: Exit status of a run whose alignment (or batch job) failed: the output exists, the score does not.
EXIT_FAILED = 3

EXAMPLES_SCORE = """a real session (docs/sync.md): calibrate the rig once on an undisturbed recording that turns it through every
axis, then score every recording with the rig's rotations (only the clock is fitted):
  imubench calibrate session/free_rotation --out rig.json
  imubench score session/trial_07 --filter vqf9d --rig rig.json
physics on one recording (--method physics) fails with exit 3, naming why, where that recording does not identify
the rotations (little rotation, a magnet near the path or on the device, a gross input mistake).

examples:
  imubench simulate C --out sim/C && imubench score sim/C --filter wb3 --method fast
  imubench score sim/C --filter wb3 --method truth          # the true clock and frames of a simulated folder
  imubench score sim/B --only wb3 --filter wb3 --method physics   # clock and frames from the raw sensors
  imubench score --reference vicon.csv --device ic3=ic3.ic3.csv --method fast --json score.json
  imubench score --reference 'broad.hdf5#optical' --device imu='broad.hdf5#imu' --filter vqf9d --method fast --mask movement
  imubench score --reference 'broad.hdf5#optical' --device imu='broad.hdf5#imu' --filter vqf9d --rig broad_rig.json \\
      --reference-delay broad --mask movement   # BROAD's optical stream is 1/240 s early
  imubench score sim/A --filter wb3 --method fast --alignment sim/B/score.json   # q_world, q_body from trial B
  imubench score --reference vicon.csv --device wb3=wb3_attitude.csv --align none --json score.json
  imubench score --reference data/broad/02_undisturbed_slow_rotation_B.hdf5#optical \\
      --device vqf=vqf.csv --align none --mask movement
  imubench score --reference trial.c3d --device ic3=ic3.ic3.csv --align none --mask 10:40
"""

EXAMPLES_SIMULATE = """examples:
  imubench simulate A --out sim/A                  # trial A with seed 0
  imubench simulate B --out sim/B-7 --seed 7
  imubench simulate C --out sim/C --set wb3.mounting=[1,0,0,0] --set vicon.occlusion_rate_hz=0.2
  imubench simulate my_trial.toml --out sim/mine   # your own trial file
  imubench simulate --list
"""

EXAMPLES_PAPER = """examples:
  imubench paper --out out/paper                       # rig and fast method, one seed (about 30 s)
  imubench paper --out out/paper-ga --method both      # the paper's GA+DTW beside the fast method
  imubench paper --out out/paper-5 --seeds 5 --force
  imubench paper --out out/paper-100 --wb3-rate 100    # the WB-3 at 100 Hz
"""

EXAMPLES_BATCH = """examples:
  imubench batch grid.toml --out out/grid                     # a local Dask cluster with 2 workers
  imubench batch grid.toml --out out/grid --scheduler tcp://10.0.0.5:8786
config (see imubench.batch):
  trials = ["A", "C"]                 # simulated trials, with their seeds
  seeds = 2
  recordings = ["session1", "sim/B"]  # and/or recording folders (relative to the config file)
  estimators = ["wb3", "vqf9d"]
  methods = ["truth", "fast"]
  [params]
  wb3 = [{acc_var_floor_g2 = 1e-4}, {acc_var_floor_g2 = 1e-2}]
"""

EXAMPLES_RECORD = """examples:
  imubench record wb3 --interface socketcan --channel can0 --out session/wb3.blf          # until Ctrl-C
  imubench record wb3 --interface pcan --channel PCAN_USBBUS1 --out wb3.asc --duration 600
  imubench record ic3 --library /opt/isense/libisense.so --out session/ic3.ic3.csv --duration 600
writes the raw CAN log (.blf, .asc, .can.csv or .log), the decoded IMU stream beside it
(wb3.imu.csv, host timestamps) and a summary (wb3.record.json: lost frames, bad frames, gaps,
reconnects); the InertiaCube3 recorder writes an InertiaCube3 log and ic3.record.json.
"""

EXAMPLES_EMULATE = """examples:
  imubench emulate wb3 --interface socketcan --channel vcan0 --trial A --seed 3   # the virtual lab's WB-3, real rate
  imubench emulate wb3 --interface socketcan --channel vcan0 --from session/wb3.blf --speed 2
"""

EXAMPLES_CALIBRATE = """examples:
  imubench simulate B --out sim/B --seed 3 && imubench calibrate sim/B --out rig.json
  imubench simulate C --out sim/C --seed 3 && imubench score sim/C --filter wb3 --rig rig.json
  imubench calibrate --reference 'data/broad/02_undisturbed_slow_rotation_B.hdf5#optical' \\
      --device imu='data/broad/02_undisturbed_slow_rotation_B.hdf5#imu' --reference-delay broad --out broad_rig.json
"""

EXAMPLES_AUDIT = """examples:
  imubench audit data/broad --out out/audit      # BROAD's optical stream is 1/240 s early: its first finding
"""

EXAMPLES_ESTIMATE = """examples:
  imubench estimate data/broad/02_undisturbed_slow_rotation_B.hdf5 --filter vqf9d --out vqf.csv
  imubench estimate imu.csv --filter vqf6d --param tauAcc=2.0 --out attitude.csv
"""


def _device_arg(text: str) -> tuple[str, str]:
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"expected NAME=FILE, got {text!r}")
    return name, path


def _mask_arg(text: str) -> str | list[tuple[float, float]]:
    if ":" not in text:
        return text
    intervals = []
    for part in text.split(","):
        start, sep, end = part.partition(":")
        try:
            intervals.append((float(start), float(end)))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected START:END[,START:END...] in seconds, got {text!r}") from None
    return intervals


def _param_arg(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected key=value, got {text!r}")
    for kind in (int, float):
        try:
            return key, kind(value)
        except ValueError:
            pass
    if value.lower() in ("true", "false"):
        return key, value.lower() == "true"
    return key, value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="imubench",
        description="Measure how well IMUs and attitude filters estimate orientation against optical motion capture.",
        epilog="Run `imubench COMMAND --help` for a command's options and examples.",
    )
    parser.add_argument("--version", action="version", version=f"imubench {__version__}")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    # the global options are accepted after the subcommand too (imubench score DIR -q)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="print nothing but errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "score",
        parents=[common],
        help="score device attitudes against a reference",
        description="Score device attitudes against a reference attitude (Vicon markers or an attitude stream). "
        "Each device is resampled by SLERP onto the reference timestamps. A FILE may name one stream as FILE#STREAM. "
        "For a real session, calibrate a rig first (imubench calibrate) and score with --rig: see the end of this help.",
        epilog=EXAMPLES_SCORE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("folder", nargs="?", metavar="DIR", help="a recording folder with a manifest.json (docs/formats.md)")
    p.add_argument("--reference", metavar="FILE", help="reference: attitude CSV, Vicon CSV, C3D, BROAD HDF5 (default: DIR's)")
    p.add_argument("--reference-delay", type=reference_delay, default=0.0, metavar="S|broad",
                   help="add S seconds to the reference's stamps (its samples happened that much later than stamped); 'broad': "
                   "1/240 s, the half mocap frame BROAD's files carry their optical stream early (docs/sync.md); default 0")
    p.add_argument(
        "--device", action="append", default=[], type=_device_arg, metavar="NAME=FILE", help="a device attitude (repeatable)"
    )
    _add_only_argument(p, "score")
    p.add_argument("--filter", metavar="NAME", help="run this estimator on raw-IMU devices (DIR's, or --device files) first")
    p.add_argument("--param", action="append", type=_param_arg, default=[], metavar="KEY=VALUE", help="estimator parameter")
    p.add_argument(
        "--method",
        "--align",
        dest="method",
        choices=tuple(METHODS),
        help="; ".join(f"{m.name}: {m.summary}" for m in METHODS.values()) + " (default: rig with --rig; else required)",
    )
    p.add_argument("--rig", type=Path, metavar="RIG.json", help="a rig calibration (imubench calibrate): every rotation from it, "
                   "only the clock estimated; beside --method fast or ga-dtw, the absolute score")
    p.add_argument(
        "--alignment",
        type=Path,
        metavar="FILE",
        help="reuse q_world and q_body saved in a score JSON (e.g. of a free-rotation trial of the same rig); "
        "only the clock is estimated (methods: " + ", ".join(m.name for m in METHODS.values() if m.holds) + ")",
    )
    p.add_argument("--hold", choices=("both", "body", "world"), default="both", help="what --alignment fixes (default both)")
    p.add_argument(
        "--fit-on",
        type=_mask_arg,
        metavar="START:END",
        help="cross-validation: fit the alignment on these reference seconds only, and report in-sample and held-out errors",
    )
    p.add_argument(
        "--body-from",
        choices=("attitude", "gyro"),
        default="attitude",
        help="fast method: q_body from the attitudes (default) or, for DIR's raw-IMU devices, from the raw gyro alone",
    )
    p.add_argument("--mask", type=_mask_arg, help="score only these reference samples: a mask name or START:END[,...] seconds")
    p.add_argument("--mask-unhealthy", action="store_true",
                   help="leave the spans the data-health checks find (saturation, repeated samples, reference glitches) out of "
                   "the fit and the score; without it they are flagged and scored")
    p.add_argument("--marker-method", choices=markers.METHODS, default="fit", help="markers to attitude (default: fit)")
    p.add_argument(
        "--markers", default=",".join(markers.DEFAULT_MARKERS), metavar="O,X,Y", help="origin, x-arm and y-arm markers (default V0,V3,V2)"
    )
    p.add_argument(
        "--max-interval", type=float, default=DEFAULT_MAX_INTERVAL_S, metavar="S", help="longest device interval to interpolate"
    )
    p.add_argument("--json", type=Path, metavar="OUT", help="write the result as JSON (docs/results.md)")
    p.add_argument("--format", choices=FORMATS, help="what is printed: a table (default in a terminal), plain text (default "
                   "in a pipe or a log), the device table as CSV, or the whole result as JSON")
    p.add_argument("--plot", type=Path, metavar="DIR", help="write figures of the run into DIR: attitudes, errors over time, "
                   "their distribution and the synchronisation, per device (PNG and PDF)")
    p.add_argument("--samples", type=Path, metavar="FILE.csv|.parquet",
                   help="write every device's error at every reference sample (docs/results.md)")
    p.add_argument("--band", type=float, metavar="S", help="GA+DTW: the Sakoe-Chiba band's half-width in seconds (default 0.25): "
                   "widen it when the result is flagged band_edge")
    p.add_argument("--force", action="store_true", help="overwrite an existing --json or --samples file")

    c = sub.add_parser(
        "calibrate",
        parents=[common],
        help="calibrate a rig on a free-rotation recording",
        description="Measure a rig's rotations and field on a rotation-rich recording (trial B) by physics: each raw "
        "device's q_body, the field (north, dip) in the reference world; an attitude-only device's q_body with q_world from "
        "the rig's north. `imubench score DIR --rig RIG.json` then scores the rig's other recordings fitting only the clock.",
        epilog=EXAMPLES_CALIBRATE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    c.add_argument("folder", nargs="?", metavar="DIR", help="a recording folder of the rig with raw IMU data (manifest.json)")
    c.add_argument("--reference", metavar="FILE", help="the reference, as for score (default: DIR's)")
    c.add_argument("--device", action="append", default=[], type=_device_arg, metavar="NAME=FILE",
                   help="a raw IMU device of the rig (repeatable), as for score")
    c.add_argument("--reference-delay", type=reference_delay, default=0.0, metavar="S|broad",
                   help="add S seconds to the reference's stamps, as for score ('broad': 1/240 s)")
    _add_only_argument(c, "calibrate")
    c.add_argument("--out", required=True, type=Path, metavar="RIG.json", help="the rig file to write")
    c.add_argument("--force", action="store_true", help="overwrite an existing rig file")

    e = sub.add_parser(
        "estimate",
        parents=[common],
        help="run an attitude estimator on raw IMU data",
        description="Run an attitude estimator on a raw IMU file and write a generic attitude CSV (t_s,qw,qx,qy,qz) "
        "on the same timestamps.",
        epilog=EXAMPLES_ESTIMATE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    e.add_argument("raw", metavar="RAW_IMU_FILE", help="raw IMU CSV, WB-3 CAN log or BROAD HDF5 (FILE#STREAM to pick a stream)")
    e.add_argument("--filter", required=True, metavar="NAME", help=f"one of {', '.join(sorted(estimators.available()))}")
    e.add_argument("--param", action="append", type=_param_arg, default=[], metavar="KEY=VALUE", help="estimator parameter")
    e.add_argument("--out", required=True, type=Path, metavar="ATTITUDE.csv", help="output attitude CSV")
    e.add_argument("--force", action="store_true", help="overwrite an existing output file")

    s = sub.add_parser(
        "simulate",
        parents=[common],
        help="simulate a trial in the virtual lab",
        description="Simulate a trial of the MuJoCo virtual lab and write a recording folder: Vicon CSV, WB-3 CAN log, "
        "InertiaCube3 log, manifest.json, truth.json and truth.h5 (docs/formats.md). The same seed gives the same files.",
        epilog=EXAMPLES_SIMULATE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    s.add_argument("trial", nargs="?", metavar="TRIAL", help="a built-in trial (A, B, C, D, ...) or a trial .toml file")
    s.add_argument("--out", type=Path, metavar="DIR", help="the recording folder to write")
    s.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a setting, e.g. wb3.rate_hz=100")
    s.add_argument("--list", action="store_true", help="list the built-in trials and exit")
    s.add_argument("--force", action="store_true", help="write into an existing, non-empty folder")

    pp = sub.add_parser(
        "paper",
        parents=[common],
        help="the paper end to end: trials A-D, tables, figures, report",
        description="Simulate trials A-D, run the WB-3 EKF and the InertiaCube3 model, calibrate each rig (seed) on its "
        "trial B and score every trial with it, beside the fitted methods, and write the paper's Tables III-VI (Markdown, "
        "CSV, JSON) with 95 % bootstrap intervals beside the true errors and the paper's, figures (PNG, PDF) and report.md.",
        epilog=EXAMPLES_PAPER,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    pp.add_argument("--out", type=Path, default=Path("out/paper"), metavar="DIR", help="output folder (default out/paper)")
    pp.add_argument("--method", choices=("fast", "ga-dtw", "both"), default="fast", help="synchronisation and alignment (default fast)")
    pp.add_argument("--seeds", type=int, default=1, metavar="N", help="seeds per trial (default 1); a seed is a rig")
    pp.add_argument("--wb3-rate", type=float, default=200.0, metavar="HZ",
                    help="the WB-3's sample rate, 200 or 100 Hz (the paper ran both; default 200)")
    pp.add_argument("--force", action="store_true", help="write into an existing, non-empty folder")

    bp = sub.add_parser(
        "batch",
        parents=[common],
        help="run a grid of jobs on Dask",
        description="Run a grid of (simulated trials x seeds, or recording folders) x estimators x parameters x methods "
        "as independent jobs on Dask and write one results table (CSV and Parquet, a row per scored device). Finished "
        "jobs are skipped when rerun; a failing job is recorded and the others finish.",
        epilog=EXAMPLES_BATCH,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    bp.add_argument("config", type=Path, metavar="CONFIG.toml", help="the grid")
    bp.add_argument("--out", type=Path, default=Path("out/batch"), metavar="DIR", help="results folder (default out/batch)")
    bp.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (default: a local cluster)")
    bp.add_argument("--workers", type=int, default=2, help="local cluster workers (default 2)")
    bp.add_argument("--force", action="store_true", help="run every job again (an earlier run's job files are replaced), "
                    "and run a grid larger than imubench.batch.MAX_JOBS")

    au = sub.add_parser(
        "audit",
        parents=[common],
        help="audit a dataset's own synchronisation and alignment against physics",
        description="For recordings that a dataset ships already synchronised and aligned (BROAD's layout: the optical "
        "attitude on the IMU's time base, in the IMU's frame, in an ENU world), measure by physics from the raw gyro, "
        "accelerometer and magnetometer the clock offset and drift, q_body and north, each with its 1-sigma, and report "
        "per recording how far the dataset's claim (offset 0, no drift, q_body identity, north along the convention's) "
        "is from it: a table, audit.json, audit.csv, audit.md and a figure (audit.png, audit.pdf).",
        epilog=EXAMPLES_AUDIT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    au.add_argument("files", nargs="+", metavar="FILE|DIR", help="recordings in BROAD's HDF5 layout (a folder: its *.hdf5 and *.h5)")
    au.add_argument("--earth", choices=("enu", "ned", "nwu"), default="enu", help="the earth convention the dataset's world claims "
                    "(default enu, BROAD's)")
    au.add_argument("--out", type=Path, metavar="DIR", help="write audit.json, audit.csv, audit.md and the figure here")
    au.add_argument("--force", action="store_true", help="overwrite the files of an earlier audit in DIR")

    rp = sub.add_parser(
        "record",
        parents=[common],
        help="record a device (WB-3 over CAN, InertiaCube3 through the isense library)",
        description="Record a device to files as the data come, losing nothing a killed recorder had written.",
        epilog=EXAMPLES_RECORD,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    rsub = rp.add_subparsers(dest="device", required=True, metavar="DEVICE")
    rw = rsub.add_parser("wb3", parents=[common], help="the WB-3 on a CAN bus (any python-can interface)")
    _add_bus_arguments(rw)
    rw.add_argument("--out", required=True, type=Path, metavar="LOG", help="raw CAN log: .blf, .asc, .can.csv or .log")
    rw.add_argument("--duration", type=float, metavar="S", help="stop after S seconds (default: at Ctrl-C)")
    rw.add_argument("--force", action="store_true", help="overwrite existing files")
    ri = rsub.add_parser("ic3", parents=[common], help="the InertiaCube3 through InterSense's isense library")
    ri.add_argument("--library", required=True, type=Path, metavar="LIB", help="the isense shared library (libisense.so, isense.dll)")
    ri.add_argument("--port", type=int, default=0, help="serial/USB port (default 0: find the tracker)")
    ri.add_argument("--station", type=int, default=1, help="station (default 1)")
    ri.add_argument("--out", required=True, type=Path, metavar="LOG.ic3.csv", help="the InertiaCube3 log to write")
    ri.add_argument("--duration", type=float, metavar="S", help="stop after S seconds (default: at Ctrl-C)")
    ri.add_argument("--force", action="store_true", help="overwrite existing files")

    ep = sub.add_parser(
        "emulate",
        parents=[common],
        help="play a WB-3 recording onto a CAN bus",
        description="Play the virtual lab's WB-3 (or a recorded CAN log or raw IMU CSV on the WB-3's ADC grid) onto a CAN bus "
        "with the WB-3 protocol, at real rate or faster.",
        epilog=EXAMPLES_EMULATE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    esub = ep.add_subparsers(dest="device", required=True, metavar="DEVICE")
    ew = esub.add_parser("wb3", parents=[common], help="the WB-3")
    _add_bus_arguments(ew)
    src = ew.add_mutually_exclusive_group(required=True)
    src.add_argument("--trial", metavar="TRIAL", help="simulate this trial and play its WB-3")
    src.add_argument("--from", dest="source", type=Path, metavar="FILE", help="a WB-3 CAN log or raw IMU CSV")
    ew.add_argument("--seed", type=int, default=0, help="seed of --trial (default 0)")
    ew.add_argument("--speed", type=float, default=1.0, help="playback speed, 1 = real rate (0: as fast as possible)")
    return parser


def _add_only_argument(p: argparse.ArgumentParser, verb: str) -> None:
    p.add_argument("--only", type=lambda text: [n.strip() for n in text.split(",") if n.strip()], metavar="NAME[,NAME]",
                   help=f"{verb} only these devices of DIR")
    p.add_argument("--allow-outside", action="store_true",
                   help="read files the manifest names outside DIR (refused by default: a manifest names files inside its folder)")


def _add_bus_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--interface", required=True, help="python-can interface: socketcan, pcan, kvaser, vector, virtual, ...")
    p.add_argument("--channel", required=True, help="the interface's channel (can0, PCAN_USBBUS1, 0, ...)")
    p.add_argument("--bitrate", type=int, default=1_000_000, help="bit/s (default 1000000, the WB-3's)")


def _deg(value: float) -> str:
    """A degree value for the table; an undefined one (NaN) as "-"."""
    return "-" if math.isnan(value) else f"{value:.3f}"


def _axis_angle(q: Any) -> str:
    """A rotation for a person: its angle and axis."""
    from imubench.core import rotations as rot

    v = rot.to_rotvec(np.asarray(q, float)[None])[0]
    angle = float(np.linalg.norm(v))
    axis = v / angle if angle > 0 else np.array([0.0, 0.0, 1.0])
    return f"{np.degrees(angle):.2f} deg about [{axis[0]:+.3f}, {axis[1]:+.3f}, {axis[2]:+.3f}]"


def _score_rows(result: ScoreResult) -> tuple[list[str], list[list[str]]]:
    """The device table: its header and one row of cells per device ("-": undefined; "failed": no score)."""
    with_truth = result.align != "truth" and any(d.true_errors is not None for d in result.devices.values())
    with_absolute = any(d.absolute and "total_rmse_deg" in d.absolute for d in result.devices.values())
    cols = (["device", "roll", "pitch", "yaw", "total", "heading", "inclination", "samples"] + (["absolute total"] if with_absolute else [])
            + (["true total"] if with_truth else []))
    rows = []
    for name, dev in result.devices.items():
        e = dev.errors
        if dev.status != "ok":
            rows.append([name, "failed", *["-"] * 5, str(e.n_samples), *(["-"] if with_absolute else []), *(["-"] if with_truth else [])])
            continue
        rows.append([
            name,
            *(_deg(v) for v in (e.rms_roll_deg, e.rms_pitch_deg, e.rms_yaw_deg, e.total_rmse_deg, e.heading_rmse_deg, e.inclination_rmse_deg)),
            str(e.n_samples),
            *([_deg(dev.absolute["total_rmse_deg"]) if dev.absolute and "total_rmse_deg" in dev.absolute else "-"] if with_absolute else []),
            *([f"{dev.true_errors.total_rmse_deg:.3f}" if dev.true_errors else "-"] if with_truth else []),
        ])
    return cols, rows


#: ``score --format``: a rich table (a terminal's default), plain text (a pipe's: no box drawing, no
#: wrapping), the device table as CSV, or the whole result as JSON (docs/results.md).
FORMATS = ("table", "plain", "csv", "json")


def _print_score(result: ScoreResult, fmt: str = "table") -> None:
    import csv

    from rich import box
    from rich.console import Console
    from rich.table import Table

    cols, rows = _score_rows(result)
    with_absolute, with_truth = "absolute total" in cols, "true total" in cols
    if fmt == "json":
        print(json_text(result.as_dict()))
        return
    if fmt == "csv":
        writer = csv.writer(sys.stdout, lineterminator="\n")
        writer.writerow([c.replace(" ", "_") for c in cols])
        writer.writerows(rows)
        return
    plain = fmt == "plain"
    table = Table(title=f"imubench score (method={result.align}, mask={result.mask or 'all'})", box=None if plain else box.HEAVY_HEAD,
                  title_justify="left" if plain else "center")
    for col in cols:
        table.add_column(col, justify="left" if col == "device" else "right", no_wrap=True)
    for row in rows:
        table.add_row(*(f"[red]{c}[/red]" if row[1] == "failed" and not plain and k < 2 else c for k, c in enumerate(row)))
    # plain: no colour, no wrapping (a log keeps each line whole); a table: the terminal's width, or the table's own if
    # that is wider (a cell is never cut short: the terminal wraps the line instead)
    needed = sum(max(len(c), *(len(r[k]) for r in rows)) + 3 for k, c in enumerate(cols)) + 1
    console = Console(soft_wrap=True, no_color=True, highlight=False, width=10_000) if plain else Console()
    if not plain and console.width < needed:
        console = Console(width=needed)
    est = (result.provenance or {}).get("estimator")
    if est:
        params = ", ".join(f"{k}={v}" for k, v in est["params"].items()) or "defaults"
        console.print(f"estimator {est['name']} ({params}) on the raw device(s) {', '.join(est['devices'])}", highlight=False)
    console.print(table)
    console.print("RMS errors in degrees: roll/pitch/yaw as the paper's Tables III-VI; total/heading/inclination as BROAD.")
    for name, dev in result.devices.items():
        st = dev.errors.total_stats
        if st is not None and dev.status == "ok":
            console.print(f"{name}: total error mean {st.mean:.3f}, std {st.std:.3f}, median {st.median:.3f}, p95 {st.p95:.3f}, "
                          f"max {st.max:.3f} deg", highlight=False)
    if any(math.isnan(e.errors.rms_roll_deg) for e in result.devices.values()):
        console.print("roll/pitch/yaw \"-\": not defined, a single-axis motion splits one rotation arbitrarily between the frames.")
    if with_absolute:
        console.print("absolute total: the same device aligned by physics or a rig, nothing fitted to its output: its whole error.")
    if with_truth:
        console.print("true total: the same device scored with the simulation's true clock and alignment.")
    for name, dev in result.devices.items():
        al = dev.alignment
        if dev.frame_conversion:
            console.print(f"{name}: {dev.frame_conversion}", highlight=False)
        if al is None or al.method == "truth":
            continue
        unc = al.uncertainty
        line = (f"{name}: offset {al.offset_s:+.4f} s (+-{unc.get('offset_s', float('nan')) * 1e3:.2f} ms), "
                f"drift {al.drift_ppm:+.1f} ppm (+-{unc.get('drift_ppm', float('nan')):.1f}), {al.runtime_s:.2f} s")
        line += f"; q_world {_axis_angle(al.q_world)}, q_body {_axis_angle(al.q_body)}"
        if dev.truth_error:
            te = dev.truth_error
            line += f"; vs truth: world {te['world_deg']:.3f} deg, body {te['body_deg']:.3f} deg, offset {te['offset_ms']:+.2f} ms, drift {te['drift_ppm']:+.1f} ppm"
        console.print(line)
        if al.diagnostics.get("latency_declared"):
            gyr = "/".join(f"{v * 1e3:.1f}" for v in al.diagnostics["latency_s"]["gyr"])
            console.print(f"  {name}: declared sensor latency taken out of the clock: gyro {gyr} ms")
        for flag in al.flags:
            console.print(f"  {name}: {flag}")
        if dev.cross_validation:
            cv = dev.cross_validation
            spans = ", ".join(f"{a:g}:{b:g}" for a, b in cv["fit_on_s"])
            console.print(f"  {name}: fitted on {spans} s: total {cv['in_sample']['total_rmse_deg']:.3f} deg there (in-sample), "
                          f"{cv['held_out']['total_rmse_deg']:.3f} deg on the rest (held out)", highlight=False)
        for reason in al.failure:
            console.print(f"  [red]{name}: alignment failed: {reason}[/red]", highlight=False)
        if al.status != "ok":
            console.print(f"  [red]{name}: not scored; its errors ({dev.errors.total_rmse_deg:.2f} deg total) are kept in the JSON "
                          "only as \"unreliable\"[/red]", highlight=False)
        if dev.absolute and "total_rmse_deg" in dev.absolute:
            a = dev.absolute
            console.print(f"  {name}: the fit absorbed a mean error of {a['absorbed_mean_error_deg']:.2f} deg: absolute ({a['method']}) "
                          f"total {a['total_rmse_deg']:.3f} deg, {a['absorbed_total_deg']:+.3f} deg on the fitted score")
        elif dev.absolute:
            console.print(f"  {name}: no absolute score ({dev.absolute['method'] or 'attitude only'}): {dev.absolute['unavailable']}")
    if result.health:
        console.print("[yellow]data health:[/yellow]", highlight=False)
        for finding in result.health:
            console.print(f"  [yellow]{finding.line()}[/yellow]", highlight=False)
    for text in result.attribution:
        console.print(f"Data: {text}")


def _run_score(args: argparse.Namespace) -> int:
    for out in (args.json, args.samples):
        if out is not None:
            check_new_file(out, overwrite=args.force)
    if args.plot is not None and args.plot.exists() and not args.plot.is_dir():
        raise ImubenchError("--plot: expected a folder, found a file", source=args.plot)
    if args.samples is not None and args.samples.suffix.lower() not in (".csv", ".parquet"):
        raise ImubenchError(f"--samples: expected a .csv or .parquet file name, got {args.samples.name}")
    session = load_session(
        args.folder, reference=args.reference, devices=args.device, raw=args.filter is not None, only=args.only,
        marker_method=args.marker_method, marker_names=[n.strip() for n in args.markers.split(",")],
        allow_outside=args.allow_outside, reference_delay_s=args.reference_delay,
    )
    if session.skipped and not args.quiet:
        print(f"not scored (raw IMU; pass --filter NAME to estimate first): {', '.join(session.skipped)}", file=sys.stderr)
    if args.method is None and args.rig is None:
        raise ImubenchError(f"score needs --method ({', '.join(METHODS)}) or --rig RIG.json")
    settings = None
    if args.band is not None:
        if args.method != "ga-dtw":
            raise ImubenchError(f"--band is GA+DTW's (--method ga-dtw), not {args.method or 'rig'}'s")
        if not (math.isfinite(args.band) and args.band > 0):
            raise ImubenchError(f"--band: expected a positive number of seconds, got {args.band}")
        from imubench.sync.ga_dtw import GaDtwSettings

        settings = GaDtwSettings(band_s=args.band)
    bar = _FitProgress(disabled=args.quiet)
    options = AlignOptions(
        held=load_alignments(args.alignment, session.devices) if args.alignment is not None else None,
        hold=args.hold, fit_on=args.fit_on, body_from=args.body_from, rig=load_rig(args.rig) if args.rig is not None else None,
        settings=settings, progress=bar,
    )
    try:
        result = evaluate(session, method=args.method or "rig", estimator=args.filter, params=dict(args.param), options=options,
                          mask=args.mask, max_interval_s=args.max_interval, mask_unhealthy=args.mask_unhealthy)
    finally:
        bar.close()
    if args.json is not None:
        write_json(result.as_dict(), args.json, overwrite=args.force)
    if args.samples is not None:
        write_columns(per_sample_errors(result), args.samples, overwrite=args.force)
    if args.plot is not None:
        from imubench.report.score_plots import plot_score

        names = plot_score(result, args.plot, overwrite=args.force)
        if not args.quiet:
            print(f"wrote {len(names)} figures to {args.plot}", file=sys.stderr)
    if not args.quiet:
        _print_score(result, args.format or ("table" if sys.stdout.isatty() else "plain"))
    failed = [name for name, d in result.devices.items() if d.status != "ok"]
    if failed:
        print(f"imubench: alignment failed for {', '.join(failed)}: no score (exit status {EXIT_FAILED})", file=sys.stderr)
        return EXIT_FAILED
    return 0


class _FitProgress:
    """A progress bar with the time remaining, per device, on stderr, for the fits that report progress (GA+DTW);
    rich is imported only when one does."""

    def __init__(self, *, disabled: bool = False) -> None:
        self.disabled = disabled
        self._bar: Any = None
        self._tasks: dict[str, Any] = {}

    def __call__(self, device: str, done: int, total: int) -> None:
        if self.disabled:
            return
        if self._bar is None:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("generations"),
                                 TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), console=Console(stderr=True))
            self._bar.start()
        if device not in self._tasks:
            self._tasks[device] = self._bar.add_task(f"GA+DTW {device}", total=total)
        self._bar.update(self._tasks[device], completed=done, total=total)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()


def _run_calibrate(args: argparse.Namespace) -> None:
    check_new_file(args.out, overwrite=args.force)
    session = load_session(args.folder, reference=args.reference, devices=args.device, raw=True, only=args.only,
                           allow_outside=args.allow_outside, reference_delay_s=args.reference_delay)
    rig = calibrate(session)
    write_json(rig.as_dict(), args.out, overwrite=args.force)
    if not args.quiet:
        doc = rig.as_dict()
        print(f"rig of {args.folder or args.reference}: north {doc['north_heading_deg']:.2f} deg (+-{rig.north_deg:.2f}) from +x, dip {doc['dip_deg']:.2f} deg, "
              f"field {float(np.linalg.norm(rig.field_world_uT)):.2f} uT")
        for name, d in rig.devices.items():
            flags = rig.diagnostics.get(name, {}).get("flags", [])
            print(f"  {name}: q_body {np.round(d.q_body, 5).tolist()} (+-{d.body_deg:.2f} deg, {d.method})"
                  + "".join(f"\n    {f}" for f in flags))
        print(f"wrote {args.out}")


def _run_estimate(args: argparse.Namespace) -> None:
    check_new_file(args.out, overwrite=args.force)
    imu = load_imu(args.raw)[0]  # the raw stream only: a log's other streams are not kept
    attitude = estimators.estimate(imu, args.filter, **dict(args.param))
    del imu  # not needed to write the attitude: a long recording's raw data is freed before the writer forks
    io.write(attitude, args.out, format="attitude-csv", overwrite=args.force)
    if not args.quiet:
        print(f"wrote {len(attitude)} samples of {args.filter} ({attitude.parent} <- {attitude.child}) to {args.out}")


def _run_simulate(args: argparse.Namespace) -> None:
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


def _run_paper(args: argparse.Namespace) -> None:
    from rich.console import Console

    from imubench.report.paper import paper

    console = Console(stderr=True, quiet=args.quiet)
    with console.status("imubench paper") as status:
        doc = paper(args.out, args.method, args.seeds, wb3_rate_hz=args.wb3_rate, overwrite=args.force,
                    progress=lambda text: status.update(f"imubench paper: {text}"))
    if not args.quiet:
        print((args.out / "tables.md").read_text())
        print(f"wrote {args.out}/report.md, tables.md, tables.csv, results.json and figures (experiment {doc['settings']['runtime_s']:.1f} s)")


def _run_batch(args: argparse.Namespace) -> int:
    from rich.progress import Progress

    from imubench.batch import BatchInterrupted, run_batch

    _stop_on_sigterm()
    try:
        with Progress(disable=args.quiet, transient=True) as bar:
            task = bar.add_task("imubench batch", total=None)
            result = run_batch(args.config, args.out, scheduler=args.scheduler, workers=args.workers, force=args.force,
                               progress=lambda done, total: bar.update(task, completed=done, total=total))
    except BatchInterrupted as stop:
        r = stop.result
        print(f"imubench: interrupted: {r['run']} job(s) finished, {r['skipped']} done before; their table is in "
              f"{args.out}/results.csv (rerun to finish the rest)", file=sys.stderr)
        return 130
    if not args.quiet:
        print(f"{result['jobs']} jobs: {result['run']} run, {result['skipped']} skipped (done before), {result['failed']} failed; "
              f"results in {args.out}/results.csv and results.parquet")
    if result["failed"]:
        print(f"imubench: {result['failed']} job(s) failed: their errors are in {args.out}/results.csv (column error)", file=sys.stderr)
        return EXIT_FAILED
    return 0


def _print_event(ev: Any) -> None:
    print(f"imubench: {ev.kind}: {ev.detail}", file=sys.stderr)


def _stop_on_sigterm() -> None:
    """SIGTERM (a service manager, ``kill``) stops a recording like Ctrl-C: files closed, summary written."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        def interrupt(signum: int, frame: Any) -> None:
            raise KeyboardInterrupt

        signal.signal(signal.SIGTERM, interrupt)


def _run_audit(args: argparse.Namespace) -> int:
    from imubench.audit import audit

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


def _run_record(args: argparse.Namespace) -> None:
    quiet = args.quiet
    _stop_on_sigterm()
    if args.device == "wb3":
        from imubench.hwdrivers.wb3.driver import bus_factory
        from imubench.hwdrivers.wb3.recorder import record

        summary = record(bus_factory(args.interface, args.channel, args.bitrate), args.out, duration_s=args.duration,
                         overwrite=args.force, on_event=None if quiet else _print_event)
        if not quiet:
            st = summary.stats
            print(f"recorded {summary.samples_written} samples ({st.frames} frames; lost {st.lost_frames}, malformed "
                  f"{sum(st.malformed.values())}, unknown {sum(st.unknown_ids.values())}, error frames {st.error_frames}) "
                  f"to {summary.paths.log}, {summary.paths.imu.name} and {summary.paths.summary.name}")
    else:
        from imubench.hwdrivers.ic3.recorder import record_ic3

        summary = record_ic3(args.library, args.out, port=args.port, station=args.station, duration_s=args.duration,
                             overwrite=args.force, on_event=None if quiet else _print_event)
        if not quiet:
            c = summary.counts
            print(f"recorded {c.written} samples (isense {summary.lib_version:g}, layout {summary.layout}; tracking lost "
                  f"{c.tracking_lost}, gaps {len(c.gaps)}) to {summary.log} and {summary.summary.name}")


def _run_emulate(args: argparse.Namespace) -> None:
    from imubench.hwdrivers.wb3.driver import Wb3Emulator, bus_factory, emulation_source

    import can

    imu, attitude = emulation_source(trial=args.trial, seed=args.seed, path=args.source)
    try:
        bus = bus_factory(args.interface, args.channel, args.bitrate)()
    except (can.CanError, OSError, ValueError, ImportError) as err:
        raise ImubenchError(f"cannot open the CAN bus (interface {args.interface!r}, channel {args.channel!r}): "
                            f"{type(err).__name__}: {err}") from None
    try:
        stats = Wb3Emulator(bus, imu, attitude, speed=args.speed or None).run()
    finally:
        bus.shutdown()
    if not args.quiet:
        print(f"sent {stats.samples} samples ({stats.frames} frames) in {stats.wall_s:.1f} s; at worst {stats.max_late_s * 1e3:.1f} ms "
              f"behind schedule; {len(stats.errors)} send errors")


COMMANDS = {"audit": _run_audit, "score": _run_score, "calibrate": _run_calibrate, "estimate": _run_estimate, "simulate": _run_simulate, "paper": _run_paper, "batch": _run_batch,
            "record": _run_record, "emulate": _run_emulate}


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = COMMANDS[args.command](args)
    except ImubenchError as err:
        print(f"imubench: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of a pipe (| head) stopped reading: not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return status or 0


if __name__ == "__main__":
    raise SystemExit(main())
