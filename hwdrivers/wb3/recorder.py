"""Record the WB-3: the raw CAN log, the decoded IMU stream and a summary, written as they come.

``record(factory, "session/wb3.blf")`` writes three files:

* ``wb3.blf`` (or ``.asc``, ``.can.csv``, ``.log``): every frame received, error and
  unknown frames included, through python-can's writer (text logs line-buffered; BLF
  unbuffered with 4 KiB containers);
* ``wb3.imu.csv``: the decoded raw IMU stream with host timestamps (a raw IMU CSV),
  appended every ``flush_interval_s``;
* ``wb3.record.json``: the decoder's counts (lost frames from the sample counter,
  malformed, unknown and error frames, gaps) and the driver's events (bus errors,
  reconnects, silences), written when recording stops.

A recorder killed mid-run leaves a raw log and an IMU CSV that the readers load up to the
last frames written (at most one BLF container or ``flush_interval_s`` of decoded samples
are lost); only the summary is missing. No existing file is replaced unless ``overwrite``.
"""

from __future__ import annotations

import struct
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can
import numpy as np

from imubench import __version__
from imubench.core.errors import ImubenchError
from imubench.hwdrivers.events import Event
from imubench.hwdrivers.wb3.driver import BusFactory, DriverSettings, Wb3Driver
from imubench.io import can_log, imu_csv
from imubench.io import wb3_protocol as protocol
from imubench.io.results import write_json

SUMMARY_SCHEMA = "imubench-wb3-record"


@dataclass(frozen=True)
class RecordPaths:
    """The three files of one recording."""

    log: Path
    imu: Path
    summary: Path

    @classmethod
    def for_log(cls, log: str | Path) -> RecordPaths:
        p = Path(log)
        if can_log.suffix_of(p) not in can_log.WRITERS:
            raise ImubenchError(f"expected a CAN log name ending in one of {sorted(can_log.WRITERS)}", source=p)
        stem = p.name[: -len(".can.csv")] if p.name.lower().endswith(".can.csv") else p.stem
        return cls(p, p.with_name(f"{stem}.imu.csv"), p.with_name(f"{stem}.record.json"))


@dataclass(frozen=True)
class RecordSummary:
    """What a recording holds and what went wrong on the way."""

    paths: RecordPaths
    started_host_s: float
    stopped_host_s: float
    samples_written: int
    stats: protocol.DecodeStats
    events: tuple[Event, ...]
    log_errors: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "schema": SUMMARY_SCHEMA,
            "schema_version": 1,
            "created_by": f"imubench {__version__} record wb3",
            "files": {"can_log": self.paths.log.name, "imu": self.paths.imu.name},
            "started_host_s": self.started_host_s,
            "stopped_host_s": self.stopped_host_s,
            "samples_written": self.samples_written,
            "frames_not_logged": self.log_errors,
            "decoder": self.stats.as_dict(),
            "events": [e.as_dict() for e in self.events],
        }


def _log_frame(writer: Any, msg: can.Message) -> bool:
    """Write one frame to the raw log. A channel the format cannot store (BLF keeps a 16-bit
    channel number, and python-can takes it from the digits of a channel name) is dropped
    from that frame rather than losing the frame; False if the frame still cannot be written."""
    try:
        writer.on_message_received(msg)
        return True
    except (struct.error, ValueError, OverflowError):
        pass
    try:
        writer.on_message_received(can.Message(timestamp=msg.timestamp, arbitration_id=msg.arbitration_id, data=msg.data,
                                               is_extended_id=msg.is_extended_id, is_error_frame=msg.is_error_frame,
                                               is_remote_frame=msg.is_remote_frame, dlc=msg.dlc, is_rx=msg.is_rx))
        return True
    except (struct.error, ValueError, OverflowError):
        return False


def record(
    factory: BusFactory,
    log: str | Path,
    *,
    duration_s: float | None = None,
    stop: threading.Event | None = None,
    overwrite: bool = False,
    settings: DriverSettings = DriverSettings(),
    flush_interval_s: float = 0.2,
    on_event: Any = None,
) -> RecordSummary:
    """Record the WB-3 on the bus that ``factory`` opens, until ``duration_s`` or ``stop``.

    Args:
        factory: opens the bus (called again after a bus error).
        log: the raw CAN log to write; the IMU CSV and summary go beside it.
        duration_s: stop after this long (None: until ``stop`` is set or KeyboardInterrupt).
        stop: set it to stop recording from another thread.
        overwrite: replace existing files (otherwise an existing one is an error, before any
            file is created).
        settings: the driver's timeouts.
        flush_interval_s: how often decoded samples are appended to the IMU CSV.
        on_event: called with each driver :class:`Event` as it happens.
    """
    paths = RecordPaths.for_log(log)
    for p in (paths.log, paths.imu, paths.summary):
        if p.exists() and not overwrite:
            raise ImubenchError("the file exists; refusing to overwrite it (pass --force)", source=p)
    if overwrite and paths.summary.exists():
        paths.summary.unlink()  # the old run's summary must not sit beside the new logs if this run is killed
    driver = Wb3Driver(factory, settings, on_event=on_event).open()  # a bus that cannot be opened leaves no files behind
    writer = can_log.open_writer(paths.log, overwrite=overwrite, line_buffered=True)
    imu = imu_csv.Appender(paths.imu, frame=protocol.SENSOR, clock="wb3", overwrite=overwrite)
    pending: list[protocol.Wb3Sample] = []
    written = log_errors = 0
    last_t = -np.inf
    started = time.time()
    last_flush = time.monotonic()

    def flush() -> None:
        nonlocal written, pending
        if pending:
            a = protocol.samples_to_arrays(pending)
            imu.add(a["t_s"], *(protocol.to_physical(a[k], k) for k in ("gyr", "acc", "mag")))
            written += len(pending)
            pending = []

    try:
        for msg, sample in driver.frames(duration_s=duration_s, stop=stop):
            if msg is not None and not _log_frame(writer, msg):
                log_errors += 1
            if sample is not None:
                if sample.t_s <= last_t:
                    driver.decoder.stats.late_frames += 1  # a host clock that went back: never a non-increasing row
                    continue
                pending.append(sample)
                last_t = sample.t_s
            if time.monotonic() - last_flush >= flush_interval_s:
                flush()
                last_flush = time.monotonic()
    except KeyboardInterrupt:
        pass
    finally:
        flush()
        driver.close()
        writer.stop()
        imu.close()
    summary = RecordSummary(paths, started, time.time(), written, driver.decoder.stats, tuple(driver.events), log_errors)
    write_json(summary.as_dict(), paths.summary, overwrite=overwrite)
    return summary
