"""What the subcommands share: what a subcommand is (:class:`Command`), the exit status of a failed result, argument
types, common options, signals."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from imubench.core.errors import ImubenchError

#: The library names the argument a caller should give or change (:attr:`ImubenchError.option`, its Python name); the
#: command line says which of its flags sets it.
OPTION_FLAGS = {"estimator": "--filter NAME", "params": "--param", "fit_on": "--fit-on", "reference_delay_s": "--reference-delay",
                "rig": "--rig RIG.json", "reference": "--reference FILE", "devices": "--device NAME=FILE",
                "folder": "a recording folder DIR, or --reference FILE", "method": "--method", "overwrite": "--force",
                "force": "--force", "overrides": "--set", "seeds": "--seeds", "wb3_rate_hz": "--wb3-rate",
                "allow_outside": "--allow-outside",
                "out": "--out", "mag_units": "--mag-units arbitrary",
                "settle_deg": "--settle-deg", "hold_s": "--settle-hold", "min_excursion_s": "--min-excursion", "rest_rad_s": "--rest-rad-s",
                "smooth_s": "--settle-deg", "runs": "--runs PATTERN", "groups": "--group NAME=PATTERN"}


def error_line(err: ImubenchError) -> str:
    """The one line the command line prints for a project error: its text and the flag that sets what it names."""
    flag = OPTION_FLAGS.get(err.option or "")
    return f"imubench: error: {err}" + (f" ({flag})" if flag else "")


@dataclass(frozen=True)
class Command:
    """A subcommand of ``imubench``: its name, what adds its options to its parser (``add_arguments(parser,
    common)``; ``common`` holds the options every subcommand takes, for a subcommand's own subcommands), what it
    runs (``run(args)`` -> exit status or None), and its help: the one line ``imubench --help`` lists, the
    description and the examples (``epilog``) of ``imubench NAME --help``."""

    name: str
    add_arguments: Callable[[argparse.ArgumentParser, argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int | None]
    help: str
    description: str
    epilog: str

    def add_parser(self, sub: Any, common: argparse.ArgumentParser) -> argparse.ArgumentParser:
        """This subcommand's parser among ``sub`` (the subparsers), with the common options and its options."""
        p = sub.add_parser(self.name, parents=[common], help=self.help, description=self.description, epilog=self.epilog,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        self.add_arguments(p, common)
        return p


#: Exit status of a run whose alignment (or batch job) failed: the output exists, the score does not.
EXIT_FAILED = 3


def device_arg(text: str) -> tuple[str, str]:
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"expected NAME=FILE, got {text!r}")
    return name, path


def mask_arg(text: str) -> str | list[tuple[Any, Any]]:
    """A mask name, or ``START:END[,...]`` in seconds on the reference clock; ``+10:+60`` counts from the reference's
    first sample (:class:`imubench.pipeline.score.FromStart`)."""
    from imubench.pipeline import FromStart

    if ":" not in text:
        return text

    def seconds(cell: str) -> Any:
        cell = cell.strip()
        return FromStart(float(cell[1:])) if cell.startswith("+") else float(cell)

    intervals = []
    for part in text.split(","):
        start, sep, end = part.partition(":")
        try:
            intervals.append((seconds(start), seconds(end)))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected START:END[,START:END...] in seconds (+S: from the first reference "
                                             f"sample), got {text!r}") from None
    return intervals


def windows_arg(text: str) -> tuple[str, ...]:
    """``100f,1s``: windows of the relative errors (:func:`imubench.measures.over_time.parse_window`)."""
    from imubench.pipeline import parse_window

    windows = tuple(w.strip() for w in text.split(",") if w.strip())
    try:
        for w in windows:
            parse_window(w)
    except ImubenchError as err:
        raise argparse.ArgumentTypeError(err.message) from None
    if not windows:
        raise argparse.ArgumentTypeError(f"expected windows such as 100f,1s, got {text!r}")
    return windows


def param_arg(text: str) -> tuple[str, Any]:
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


def add_recording_arguments(p: argparse.ArgumentParser, verb: str, *, folder_help: str, device_help: str) -> None:
    """The options that name a recording, shared by the subcommands that read one: a folder, or a reference and
    devices (``FILE#STREAM``), the reference's known delay, and which of a folder's devices to take."""
    from imubench.pipeline import reference_delay

    p.add_argument("folder", nargs="?", metavar="DIR", help=folder_help)
    p.add_argument("--reference", metavar="FILE", help="reference: attitude CSV, Vicon CSV, C3D, BROAD HDF5 (default: DIR's)")
    p.add_argument("--reference-delay", type=reference_delay, default=0.0, metavar="S|broad",
                   help="add S seconds to the reference's stamps (its samples happened that much later than stamped); 'broad': "
                   "1/240 s, the half mocap frame BROAD's files carry their optical stream early (docs/sync.md); default 0")
    p.add_argument("--device", action="append", default=[], type=device_arg, metavar="NAME=FILE", help=device_help)
    p.add_argument("--only", type=lambda text: [n.strip() for n in text.split(",") if n.strip()], metavar="NAME[,NAME]",
                   help=f"{verb} only these devices of DIR")
    p.add_argument("--allow-outside", action="store_true",
                   help="read files the manifest names outside DIR (refused by default: a manifest names files inside its folder)")
    add_mag_units_argument(p)


def add_mag_units_argument(p: argparse.ArgumentParser) -> None:
    """``--mag-units``: a raw device's magnetometer in arbitrary units (:func:`imubench.core.series.magnetometer_units`)."""
    from imubench.core.series import MAG_UNITS

    p.add_argument("--mag-units", choices=MAG_UNITS, metavar="uT|arbitrary",
                   help="the raw devices' magnetometer units: 'arbitrary' for one normalised or in raw counts (only its direction "
                   "is used, scaled to a nominal 50 uT; the field-strength checks are skipped); default: as the file or the "
                   "manifest declares, else uT")


def stop_on_sigterm() -> None:
    """SIGTERM (a service manager, ``kill``) stops a recording like Ctrl-C: files closed, summary written."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        def interrupt(signum: int, frame: Any) -> None:
            raise KeyboardInterrupt

        signal.signal(signal.SIGTERM, interrupt)
