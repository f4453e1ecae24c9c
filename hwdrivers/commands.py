"""``imubench record`` and ``imubench emulate``: the drivers' subcommands, which the command line finds through its
entry-point group ``imubench.commands`` (pyproject.toml), as it would an outside package's: the drivers sit on top
of the command line, and nothing under it names them. The bus options and the event printer are theirs alone."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from imubench.cli.common import Command, stop_on_sigterm
from imubench.core.errors import ImubenchError


def add_bus_arguments(p: argparse.ArgumentParser) -> None:
    """A CAN bus's options (python-can's interface and channel, the bit rate)."""
    p.add_argument("--interface", required=True, help="python-can interface: socketcan, pcan, kvaser, vector, virtual, ...")
    p.add_argument("--channel", required=True, help="the interface's channel (can0, PCAN_USBBUS1, 0, ...)")
    p.add_argument("--bitrate", type=int, default=1_000_000, help="bit/s (default 1000000, the WB-3's)")


def print_event(ev: Any) -> None:
    """A recorder's or emulator's event (a lost frame, a reconnect) on stderr."""
    print(f"imubench: {ev.kind}: {ev.detail}", file=sys.stderr)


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


def add_record_arguments(rp: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``record`` subcommand's options."""
    rsub = rp.add_subparsers(dest="device", required=True, metavar="DEVICE")
    rw = rsub.add_parser("wb3", parents=[common], help="the WB-3 on a CAN bus (any python-can interface)")
    add_bus_arguments(rw)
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


def add_emulate_arguments(ep: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    """The ``emulate`` subcommand's options."""
    esub = ep.add_subparsers(dest="device", required=True, metavar="DEVICE")
    ew = esub.add_parser("wb3", parents=[common], help="the WB-3")
    add_bus_arguments(ew)
    src = ew.add_mutually_exclusive_group(required=True)
    src.add_argument("--trial", metavar="TRIAL", help="simulate this trial and play its WB-3")
    src.add_argument("--from", dest="source", type=Path, metavar="FILE", help="a WB-3 CAN log or raw IMU CSV")
    ew.add_argument("--seed", type=int, default=0, help="seed of --trial (default 0)")
    ew.add_argument("--speed", type=float, default=1.0, help="playback speed, 1 = real rate (0: as fast as possible)")


def run_record(args: argparse.Namespace) -> None:
    quiet = args.quiet
    stop_on_sigterm()
    if args.device == "wb3":
        from imubench.hwdrivers.wb3.driver import bus_factory
        from imubench.hwdrivers.wb3.recorder import record

        summary = record(bus_factory(args.interface, args.channel, args.bitrate), args.out, duration_s=args.duration,
                         overwrite=args.force, on_event=None if quiet else print_event)
        if not quiet:
            st = summary.stats
            print(f"recorded {summary.samples_written} samples ({st.frames} frames; lost {st.lost_frames}, malformed "
                  f"{sum(st.malformed.values())}, unknown {sum(st.unknown_ids.values())}, error frames {st.error_frames}) "
                  f"to {summary.paths.log}, {summary.paths.imu.name} and {summary.paths.summary.name}")
    else:
        from imubench.hwdrivers.ic3.recorder import record_ic3

        summary = record_ic3(args.library, args.out, port=args.port, station=args.station, duration_s=args.duration,
                             overwrite=args.force, on_event=None if quiet else print_event)
        if not quiet:
            c = summary.counts
            print(f"recorded {c.written} samples (isense {summary.lib_version:g}, layout {summary.layout}; tracking lost "
                  f"{c.tracking_lost}, gaps {len(c.gaps)}) to {summary.log} and {summary.summary.name}")


def run_emulate(args: argparse.Namespace) -> None:
    import can

    from imubench.hwdrivers.wb3.driver import Wb3Emulator, bus_factory, emulation_source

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


RECORD = Command(
    "record", add_record_arguments, run_record,
    help="record a device (WB-3 over CAN, InertiaCube3 through the isense library)",
    description="Record a device to files as the data come, losing nothing a killed recorder had written.",
    epilog=EXAMPLES_RECORD,
)
EMULATE = Command(
    "emulate", add_emulate_arguments, run_emulate,
    help="play a WB-3 recording onto a CAN bus",
    description="Play the virtual lab's WB-3 (or a recorded CAN log or raw IMU CSV on the WB-3's ADC grid) onto a CAN bus "
            "with the WB-3 protocol, at real rate or faster.",
    epilog=EXAMPLES_EMULATE,
)
