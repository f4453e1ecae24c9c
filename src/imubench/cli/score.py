"""``imubench score``: score device attitudes against a reference (the evaluation path, :func:`imubench.pipeline.evaluation.evaluate`)."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
from pathlib import Path
from typing import Any

from imubench import estimators
from imubench.cli.common import EXIT_FAILED, Command, add_recording_arguments, mask_arg, param_arg, windows_arg
from imubench.cli.tables import FORMATS, print_score
from imubench.core import markers
from imubench.core.errors import ImubenchError
from imubench.core.stages import Stages
from imubench.io.results import check_new_file, write_columns, write_json
from imubench.pipeline import (
    DEFAULT_MAX_INTERVAL_S,
    DEFAULT_WINDOWS,
    METHODS,
    Acceptance,
    AlignOptions,
    Thresholds,
    evaluate,
    load_alignments,
    load_rig,
    load_session,
    per_sample_errors,
    resolve_intervals,
)

EXAMPLES = """a real session (docs/sync.md): calibrate the rig once on an undisturbed recording that turns it through every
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


def add_arguments(p: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``score`` subcommand's options."""
    add_recording_arguments(p, "score", folder_help="a recording folder with a manifest.json (docs/formats.md)",
                            device_help="a device attitude (repeatable)")
    p.add_argument("--filter", metavar="NAME", help="run this estimator on raw-IMU devices (DIR's, or --device files) first")
    p.add_argument("--param", action="append", type=param_arg, default=[], metavar="KEY=VALUE", help="estimator parameter")
    p.add_argument(
        "--method",
        "--align",
        dest="method",
        choices=tuple(METHODS),
        help="; ".join(f"{m.name}: {m.summary}" for m in METHODS.values()) + " (default: rig with --rig; else required)",
    )
    p.add_argument("--rig", type=Path, metavar="RIG.json", help="a rig calibration (imubench calibrate): every rotation from it, "
                   "only the clock estimated; beside --method fast or ga-dtw, the absolute score")
    p.add_argument("--score-tolerance", type=float, default=None, metavar="DEG",
                   help="with physics or a rig: the most the alignment's stated 1-sigmas may move the total RMSE (its 1-sigma, degrees; "
                        f"default {Acceptance().max_score_sigma_deg:g}) and a rig this recording disagrees with may move it; beyond, no score "
                        "(exit 3)")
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
        type=mask_arg,
        metavar="START:END",
        help="cross-validation: fit the alignment on these reference seconds only, and report in-sample and held-out errors",
    )
    p.add_argument(
        "--body-from",
        choices=("attitude", "gyro"),
        default="attitude",
        help="fast method: q_body from the attitudes (default) or, for DIR's raw-IMU devices, from the raw gyro alone",
    )
    p.add_argument("--mask", type=mask_arg, help="score only these reference samples: a mask name or START:END[,...] seconds on "
                   "the reference clock; +S counts from the first reference sample (+10:+60 on a bag's epoch clock)")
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
    p.add_argument("--relative", type=windows_arg, default=DEFAULT_WINDOWS, metavar="W[,W...]",
                   help="the relative errors' windows: N f for N samples (evo's --delta N --delta_unit f, consecutive pairs), "
                   "T s for T seconds (default " + ",".join(DEFAULT_WINDOWS) + ")")
    p.add_argument("--settle-deg", type=float, default=2.0, metavar="DEG",
                   help="the total error is settled at or under this (its 0.5 s moving RMS), for the convergence and the excursions "
                   "(default 2)")
    p.add_argument("--settle-hold", type=float, default=2.0, metavar="S", help="for at least this long, seconds (default 2)")
    p.add_argument("--min-excursion", type=float, default=0.0, metavar="S",
                   help="an excursion over --settle-deg shorter than this is none, seconds (default 0: every one counts)")
    p.add_argument("--rest-rad-s", type=float, default=0.1, metavar="RAD_S",
                   help="the reference is at rest under this angular rate (1 s mean), for the errors at rest and in motion (default 0.1)")
    p.add_argument("--json", type=Path, metavar="OUT", help="write the result as JSON (docs/results.md)")
    p.add_argument("--format", choices=FORMATS, help="what is printed: a table (default in a terminal), plain text (default "
                   "in a pipe or a log), the device table as CSV, or the whole result as JSON")
    p.add_argument("--plot", type=Path, metavar="DIR", help="write figures of the run into DIR: attitudes, errors over time, "
                   "their distribution and the synchronisation, per device (PNG and PDF)")
    p.add_argument("--unwrap", action="store_true", help="--plot: draw roll and yaw unwrapped (default: in (-180, 180] deg)")
    p.add_argument("--samples", type=Path, metavar="FILE.csv|.parquet",
                   help="write every device's error at every reference sample (docs/results.md)")
    p.add_argument("--band", type=float, metavar="S", help="GA+DTW: the Sakoe-Chiba band's half-width in seconds (default 0.25): "
                   "widen it when the result is flagged band_edge")
    p.add_argument("--force", action="store_true", help="overwrite an existing --json or --samples file")


def run(args: argparse.Namespace) -> int:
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
        allow_outside=args.allow_outside, reference_delay_s=args.reference_delay, mag_units=args.mag_units,
        meanwhile=("estimator set-up", lambda: estimators.warm(args.filter)) if args.filter is not None else None,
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
        from imubench.pipeline import GaDtwSettings

        settings = GaDtwSettings(band_s=args.band)
    bar = _FitProgress(disabled=args.quiet)
    options = AlignOptions(
        held=load_alignments(args.alignment, session.devices) if args.alignment is not None else None,
        hold=args.hold, fit_on=resolve_intervals(session.reference, args.fit_on) if isinstance(args.fit_on, list) else args.fit_on,
        body_from=args.body_from, rig=load_rig(args.rig) if args.rig is not None else None,
        settings=settings, progress=bar,
    )
    if args.score_tolerance is not None:
        if not (math.isfinite(args.score_tolerance) and args.score_tolerance > 0):
            raise ImubenchError(f"--score-tolerance: expected a positive number of degrees, got {args.score_tolerance}")
        options = dataclasses.replace(options, acceptance=dataclasses.replace(options.acceptance, max_score_sigma_deg=args.score_tolerance))
    thresholds = Thresholds(settle_deg=args.settle_deg, hold_s=args.settle_hold, min_excursion_s=args.min_excursion, rest_rad_s=args.rest_rad_s)
    try:
        result = evaluate(session, method=args.method or "rig", estimator=args.filter, params=dict(args.param), options=options,
                          mask=args.mask, max_interval_s=args.max_interval, mask_unhealthy=args.mask_unhealthy, windows=args.relative,
                          thresholds=thresholds)
    finally:
        bar.close()
    stages = Stages()  # the writing, after the evaluation's stages (the JSON is written last: its own time is not in it)
    if args.samples is not None:
        with stages("write samples"):
            try:
                columns = per_sample_errors(result)
            except ImubenchError as err:  # every alignment failed: the result (exit 3) is still written, without samples
                columns = None
                print(f"imubench: no samples file written: {err.message}", file=sys.stderr)
            if columns is not None:
                write_columns(columns, args.samples, overwrite=args.force)
    if args.plot is not None:
        from imubench.report.score_plots import plot_score

        with stages("plots"):
            names = plot_score(result, args.plot, overwrite=args.force, unwrap=args.unwrap)
        if not args.quiet:
            print(f"wrote {len(names)} figures to {args.plot}", file=sys.stderr)
    if args.json is not None:
        doc = result.as_dict()
        doc["provenance"]["timing_s"] = {**doc["provenance"].get("timing_s", {}), **stages.seconds}
        if args.samples is not None and args.samples.exists():  # imubench compare finds the per-sample errors from the score
            doc["outputs"] = {"samples": os.path.relpath(args.samples.absolute(), args.json.absolute().parent)}
        write_json(doc, args.json, overwrite=args.force)
    if not args.quiet:
        print_score(result, args.format or ("table" if sys.stdout.isatty() else "plain"))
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


COMMAND = Command(
    "score", add_arguments, run,
    help="score device attitudes against a reference",
    description="Score device attitudes against a reference attitude (Vicon markers or an attitude stream). "
        "Each device is resampled by SLERP onto the reference timestamps. A FILE may name one stream as FILE#STREAM. "
        "For a real session, calibrate a rig first (imubench calibrate) and score with --rig: see the end of this help.",
    epilog=EXAMPLES,
)
