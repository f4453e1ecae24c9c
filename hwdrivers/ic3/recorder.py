"""Record the InertiaCube3 through the isense library: an InertiaCube3 log written as it comes.

Every sample the library's ring buffer kept between reads is written (not only the newest,
as polling ``ISD_GetTrackingData`` without the ring buffer does: the irregular ~40 Hz of the
paper's Fig. 6). A read returns a burst of samples stamped by the tracker's clock; each is
written at ``t_dev + offset``, where ``offset`` is the smallest ``t_read - t_dev_newest`` seen
so far (the read that waited least; the first 0.5 s are held until it has settled), so ``host_time_s`` is on the host clock, keeps the
device's own spacing, and carries no read-latency jitter.

Written beside ``out`` (``ic3.ic3.csv``): ``ic3.record.json`` with the counts (samples,
samples with tracking lost, which are not written, repeated time stamps, gaps in the device
time that mean the ring buffer overflowed) and the events (silence, recovery).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from imubench import __version__
from imubench.core.errors import ImubenchError
from imubench.hwdrivers.events import Event, EventLog
from imubench.hwdrivers.ic3.isense import IsenseLibrary
from imubench.io import ic3_log
from imubench.io.results import write_json

SUMMARY_SCHEMA = "imubench-ic3-record"
NOMINAL_RATE_HZ = 180.0


@dataclass
class Ic3Counts:
    """What the recorder saw."""

    samples: int = 0
    written: int = 0
    tracking_lost: int = 0
    repeated_time: int = 0
    gaps: list[tuple[float, float]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"samples": self.samples, "written": self.written, "tracking_lost": self.tracking_lost,
                "repeated_time": self.repeated_time, "gaps_device_s": [list(g) for g in self.gaps]}


@dataclass(frozen=True)
class Ic3RecordSummary:
    log: Path
    summary: Path
    lib_version: float
    layout: str
    started_host_s: float
    stopped_host_s: float
    counts: Ic3Counts
    events: tuple[Event, ...]

    def as_dict(self) -> dict[str, Any]:
        return {
            "schema": SUMMARY_SCHEMA, "schema_version": 1, "created_by": f"imubench {__version__} record ic3",
            "files": {"ic3_log": self.log.name}, "isense_version": self.lib_version, "struct_layout": self.layout,
            "started_host_s": self.started_host_s, "stopped_host_s": self.stopped_host_s,
            "counts": self.counts.as_dict(), "events": [e.as_dict() for e in self.events],
        }


def summary_path(log: Path) -> Path:
    name = log.name
    stem = name[: -len(".ic3.csv")] if name.endswith(".ic3.csv") else log.stem
    return log.with_name(f"{stem}.record.json")


def record_ic3(
    library: str | Path,
    out: str | Path,
    *,
    port: int = 0,
    station: int = 1,
    duration_s: float | None = None,
    stop: threading.Event | None = None,
    poll_interval_s: float = 0.01,
    silence_timeout_s: float = 0.5,
    settle_s: float = 0.5,
    overwrite: bool = False,
    on_event: Any = None,
) -> Ic3RecordSummary:
    """Record station ``station`` of the tracker on ``port`` to the InertiaCube3 log ``out``.

    The first ``settle_s`` of samples are held until the host-to-device offset (the least
    read latency) has settled, then written; after that every read is appended at once.
    """
    out = Path(out)
    summary = summary_path(out)
    for p in (out, summary):
        if p.exists() and not overwrite:
            raise ImubenchError("the file exists; refusing to overwrite it (pass --force)", source=p)
    lib = IsenseLibrary(library)
    if overwrite and summary.exists():
        summary.unlink()  # the old run's summary must not sit beside the new log if this run is killed
    log = EventLog(on_event)
    counts = Ic3Counts()
    started = time.time()
    end = None if duration_s is None else time.monotonic() + duration_s
    last_dev, last_host, last_new, silent = None, -float("inf"), time.time(), False
    offset, first_dev = float("inf"), None
    pending: list[tuple[float, tuple[float, float, float]]] = []  # (device time, yaw pitch roll)

    def write_pending() -> None:
        nonlocal last_host
        times, angles = [], []
        for t_dev, ypr in pending:
            host = t_dev + offset
            if host <= last_host:  # the offset estimate improved by more than a sample interval
                counts.repeated_time += 1
                continue
            last_host = host
            times.append(host)
            angles.append(ypr)
        pending.clear()
        if times:
            writer.add(times, angles)
            counts.written += len(times)

    with lib.open(port, station=station) as tracker, ic3_log.Appender(out, overwrite=overwrite) as writer:
        try:
            while not (stop is not None and stop.is_set()) and (end is None or time.monotonic() < end):
                time.sleep(poll_interval_s)
                try:
                    burst = tracker.read()
                except ImubenchError as err:
                    log.add("read-failed", str(err))
                    break
                t_read = time.time()
                if not burst:
                    if not silent and t_read - last_new > silence_timeout_s:
                        silent = True
                        log.add("silent", f"no new sample for {silence_timeout_s} s")
                    continue
                if silent:
                    silent = False
                    log.add("answering", f"first sample after {t_read - last_new:.3f} s")
                last_new = t_read
                counts.samples += len(burst)
                offset = min(offset, t_read - burst[-1].device_time_s)
                for s in burst:
                    if s.tracking_status == 0:
                        counts.tracking_lost += 1
                        continue
                    if last_dev is not None and s.device_time_s <= last_dev:
                        counts.repeated_time += 1
                        continue
                    if last_dev is not None and s.device_time_s - last_dev > 2.5 / NOMINAL_RATE_HZ:
                        counts.gaps.append((last_dev, s.device_time_s))
                    last_dev = s.device_time_s
                    first_dev = s.device_time_s if first_dev is None else first_dev
                    pending.append((s.device_time_s, s.euler_deg))
                if last_dev is not None and last_dev - first_dev >= settle_s:
                    write_pending()
        except KeyboardInterrupt:
            pass
        finally:
            write_pending()
        version, layout = tracker.lib_version, tracker.layout.name
    result = Ic3RecordSummary(out, summary, version, layout, started, time.time(), counts, tuple(log.events))
    write_json(result.as_dict(), summary, overwrite=overwrite)
    return result
