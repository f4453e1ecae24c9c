"""WB-3 over CAN end to end: N minutes of 200 Hz data from the emulator, recorded off python-can's virtual bus.

The data are the virtual lab's trial A (raw counts and on-board attitude), repeated to the
length asked. The emulator plays them at real rate (``--speed 1``) or as fast as it can
(``--speed 0``); the recorder writes the raw CAN log and the decoded IMU CSV. Reported: the
samples and frames sent and received, the frames lost (from the sample counter), whether the
decoded samples equal the emitted ones, the wall time, and how far the emulator fell behind
its schedule at worst.

Run:
    python bench/wb3_can_throughput.py --minutes 10 --speed 1      # ten minutes at real rate (takes ten minutes)
    python bench/wb3_can_throughput.py --minutes 10 --speed 0      # the same data as fast as possible
Results are appended to bench/results/wb3_can.md, a row per run, each with its provenance line.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import threading
import time
from pathlib import Path

import can
import numpy as np
from provenance import footer

from imubench import io
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.estimators import estimate
from imubench.hwdrivers.wb3.driver import DriverSettings, Wb3Emulator, bus_factory
from imubench.hwdrivers.wb3.recorder import RecordPaths, record
from imubench.io import wb3_protocol as protocol
from imubench.sim import load_trial, simulate

RESULTS = Path(__file__).parent / "results" / "wb3_can.md"


def long_stream(minutes: float, seed: int = 0) -> tuple[ImuSeries, AttitudeSeries]:
    """Trial A's WB-3 (raw and on-board attitude) repeated to ``minutes`` at 200 Hz."""
    one = simulate(load_trial("A"), seed).wb3
    q = estimate(one, "wb3").q_wxyz
    n = int(round(minutes * 60 * protocol.RATE_HZ))
    idx = np.arange(n) % len(one)
    t = 1_767_225_600.0 + np.arange(n) / protocol.RATE_HZ
    imu = ImuSeries(t, one.gyr_rad_s[idx], one.acc_m_s2[idx], one.mag_uT[idx], frame=protocol.SENSOR, clock="wb3")
    return imu, AttitudeSeries(t, q[idx], protocol.EARTH, protocol.SENSOR, clock="wb3")


def run(minutes: float, speed: float | None, log_suffix: str = ".blf") -> dict:
    imu, attitude = long_stream(minutes)
    channel = f"bench-{time.time_ns()}"
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / f"wb3{log_suffix}"
        stop, out = threading.Event(), {}
        settings = DriverSettings(silence_timeout_s=1.0)
        rec = threading.Thread(target=lambda: out.update(s=record(bus_factory("virtual", channel), log, stop=stop, settings=settings)))
        cpu0 = resource.getrusage(resource.RUSAGE_SELF)
        rec.start()
        time.sleep(0.2)
        tx = can.Bus(interface="virtual", channel=channel)
        t0 = time.monotonic()
        sent = Wb3Emulator(tx, imu, attitude, speed=speed).run()
        while out.get("s") is None and time.monotonic() - t0 < sent.wall_s * 10 + 60:
            n = sum(1 for _ in open(RecordPaths.for_log(log).imu)) - 3 if RecordPaths.for_log(log).imu.exists() else 0
            if n >= sent.samples:
                break
            time.sleep(0.2)
        stop.set()
        rec.join()
        wall = time.monotonic() - t0
        cpu1 = resource.getrusage(resource.RUSAGE_SELF)
        tx.shutdown()
        summary = out["s"]
        got = io.read(RecordPaths.for_log(log).imu).pick(ImuSeries)
        raw = io.read(log)
        sent_counts = protocol.series_to_counts(imu)
        got_counts = protocol.series_to_counts(got)
        equal = len(got) == len(imu) and all(np.array_equal(got_counts[k], sent_counts[k]) for k in protocol.TRIADS)
        raw_equal = len(raw.pick(ImuSeries)) == len(imu) and np.array_equal(raw.pick(ImuSeries).gyr_rad_s, imu.gyr_rad_s)
        q_err = None
        if "attitude" in raw.streams:
            from imubench.core import rotations as rot

            q_err = float(np.degrees(rot.angle_between(raw.pick(AttitudeSeries).q_wxyz, attitude.q_wxyz)).max())
        return {
            "minutes": minutes, "speed": speed or "max", "log": log_suffix, "samples_sent": sent.samples, "frames_sent": sent.frames,
            "frames_received": summary.stats.frames, "lost_frames": summary.stats.lost_frames,
            "samples_decoded": summary.samples_written, "decoded_equal": equal, "raw_log_equal": raw_equal,
            "attitude_max_err_deg": q_err, "emulator_wall_s": sent.wall_s, "emulator_max_late_ms": sent.max_late_s * 1e3,
            "total_wall_s": wall, "cpu_s": (cpu1.ru_utime + cpu1.ru_stime) - (cpu0.ru_utime + cpu0.ru_stime),
            "log_mb": log.stat().st_size / 1e6 if log.exists() else None,
        }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--speed", type=float, default=1.0, help="1 = real rate, 0 = as fast as possible")
    ap.add_argument("--log", default=".blf", help="raw log suffix: .blf, .asc, .can.csv, .log")
    args = ap.parse_args()
    r = run(args.minutes, args.speed or None, args.log)
    line = (f"| {r['minutes']:g} min | {r['speed']} | {r['log']} | {r['samples_sent']} | {r['frames_sent']} | {r['frames_received']} | "
            f"{r['lost_frames']} | {r['samples_decoded']} | {r['decoded_equal']} / {r['raw_log_equal']} | {r['attitude_max_err_deg']:.4f} | "
            f"{r['emulator_wall_s']:.1f} | {r['emulator_max_late_ms']:.1f} | {r['total_wall_s']:.1f} | {r['cpu_s']:.1f} | {r['log_mb']:.1f} |")
    header = ("| data | speed | log | samples sent | frames sent | frames received | lost frames | samples decoded | decoded = sent "
              "(CSV / raw log) | attitude max err (deg) | emulator wall (s) | emulator max late (ms) | total wall (s) | CPU (s) | log (MB) |\n"
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n")
    title = ("# WB-3 over CAN: emulator -> virtual bus -> recorder\n\n`python bench/wb3_can_throughput.py --minutes M --speed S`"
             " (2 cores, python-can 4.6 virtual bus)\n\n")
    old = RESULTS.read_text().splitlines() if RESULTS.exists() else []
    rows = [r for r in old if r.startswith("| ") and not r.startswith("| data ")]
    runs = [r for r in old if r.startswith("- row ")]  # each row's own provenance line
    rows.append(line)
    runs.append(f"- row {len(rows)}: {footer()}")
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(title + header + "\n".join(rows) + "\n\n" + "\n".join(runs) + "\n")
    print(header + line)


if __name__ == "__main__":
    main()
