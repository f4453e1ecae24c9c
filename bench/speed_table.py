"""The speed rows of issue 15's table, each measured as a user meets it, on the data in the repository.

    python bench/speed_table.py [--repeat 5] [--skip-long]

Rows (seconds; best and median of ``--repeat`` where repeated):

* the fast method on each real 3-minute BROAD recording (286 Hz), the WB-3 EKF's attitude: its
  alignment ``runtime_s``, in one process;
* the same as whole processes: ``imubench score --reference B#optical --device wb3=ATT.csv --method fast``
  (the attitude estimated beforehand), and with the raw IMU and ``--filter wb3`` (which adds the
  EKF and the physics alignment of the absolute score);
* a fit that cannot succeed: BROAD 07's first 90 s with the gyro clipped at 2 rad/s (``runtime_s``);
* the WB-3 EKF kernel per sample, beside VQF (bench/test_speed_estimators.py has the pytest-benchmark);
* ``imubench --help``;
* long (skipped with ``--skip-long``): GA+DTW on trial A (one run; a clean device, then the trial's own
  WB-3 EKF and InertiaCube3 attitudes as simulated), GA+DTW on BROAD 02 (286 Hz
  reference, the fitness at its default 100 Hz), and ``imubench paper --method both``.

The 1 h recording has its own script (bench/hour.py). Writes bench/results/speed_table.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from provenance import write_result
from startup import wall  # a sibling script in bench/: best and median wall time of fresh processes

REPO = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "speed_table.md"
BROAD = {name: REPO / "data" / "broad" / f"{name}.hdf5" for name in ("02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B")}
EXE = [sys.executable, "-m", "imubench.cli.main"]


def session(path: Path, seconds: float | None = None, clip_rad_s: float | None = None):
    from imubench.pipeline.evaluation import Session
    from imubench.pipeline.loading import load_session

    s = load_session(reference=f"{path}#optical", devices=[("imu", f"{path}#imu")], raw=True)
    imu, ref = s.devices["imu"], s.reference
    if seconds is not None:
        keep = imu.t_s < imu.t_s[0] + seconds
        gyr = imu.gyr_rad_s[keep] if clip_rad_s is None else np.clip(imu.gyr_rad_s[keep], -clip_rad_s, clip_rad_s)
        imu = dataclasses.replace(imu, t_s=imu.t_s[keep], gyr_rad_s=gyr, acc_m_s2=imu.acc_m_s2[keep],
                                  mag_uT=None if imu.mag_uT is None else imu.mag_uT[keep])
        ref = ref.subset(ref.t_s < ref.t_s[0] + seconds + 5.0)
    return Session(ref, {"imu": imu})


def fast_runtime(sess, repeat: int) -> tuple[float, float, str]:
    from imubench.pipeline.evaluation import estimate_devices
    from imubench.sync.methods import METHODS, AlignOptions, AlignRequest, run_fit

    att, raw = estimate_devices(sess, "wb3")
    request = AlignRequest("imu", sess.reference, att["imu"], raw["imu"], None, None, AlignOptions())
    runs = [run_fit(METHODS["fast"], request).alignment for _ in range(repeat + 1)][1:]  # the first warms the caches
    times = [al.runtime_s for al in runs]
    return min(times), statistics.median(times), runs[-1].status


def kernel_us(repeat: int) -> tuple[float, float]:
    from imubench.estimators import estimate
    from imubench.estimators import wb3 as W
    from imubench.sim import load_trial, simulate

    imu = simulate(load_trial("A"), 0).wb3
    W.run(imu)
    estimate(imu, "vqf9d")
    ours, vqf = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        W.run(imu)
        ours.append((time.perf_counter() - t) / len(imu) * 1e6)
        t = time.perf_counter()
        estimate(imu, "vqf9d")
        vqf.append((time.perf_counter() - t) / len(imu) * 1e6)
    return min(ours), min(vqf)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-long", action="store_true", help="skip GA+DTW and the paper job")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, path in BROAD.items():
            best, median, status = fast_runtime(session(path), args.repeat)
            rows.append((f"fast method, {name[:2]} (286 Hz, 3 min), alignment runtime_s", best, median, "<= 0.2", status))
            att = Path(tmp) / f"{name[:2]}.csv"
            subprocess.run([*EXE, "estimate", f"{path}#imu", "--filter", "wb3", "--out", str(att), "-q"], cwd=REPO, check=True)
            best, median = wall([*EXE, "score", "--reference", f"{path}#optical", "--device", f"wb3={att}", "--method", "fast", "-q"],
                                args.repeat)
            rows.append((f"whole process: score {name[:2]} --device wb3=ATT.csv --method fast", best, median, "<= 1.0", ""))
            best, median = wall([*EXE, "score", "--reference", f"{path}#optical", "--device", f"imu={path}#imu", "--filter", "wb3",
                                 "--method", "fast", "-q"], args.repeat)
            rows.append((f"whole process: score {name[:2]} raw IMU --filter wb3 --method fast (+ EKF, physics absolute)", best, median,
                         "-", ""))
    best, median, status = fast_runtime(session(BROAD["07_undisturbed_fast_rotation_B"], 90.0, 2.0), args.repeat)
    rows.append(("fast method, a fit that cannot succeed (BROAD 07, 90 s, gyro clipped at 2 rad/s)", best, median,
                 "no slower than a good fit", status))
    ours, vqf = kernel_us(args.repeat)
    rows.append(("WB-3 EKF kernel, us/sample (trial A, 20,000 samples)", ours, ours, "<= 1.0", f"VQF {vqf:.2f} us/sample"))
    best, median = wall([*EXE, "--help"], args.repeat)
    rows.append(("imubench --help", best, median, "fast", ""))
    if not args.skip_long:
        from test_speed_sync import aligned, clean_device

        ref, dev = clean_device("A")
        aligned(ref.subset(ref.t_s < 5), dev, "ga-dtw")  # compile outside the timing
        al = aligned(ref, dev, "ga-dtw").alignment
        rows.append((f"GA+DTW trial A ({len(ref)} samples, 500 x 200), runtime_s", al.runtime_s, al.runtime_s, "<= 10",
                     "a clean device: the true attitude plus 0.5 deg noise"))
        from imubench.pipeline.evaluation import evaluate
        from imubench.pipeline.loading import load_session

        with tempfile.TemporaryDirectory() as tmp:  # the same trial's own devices, as `imubench score A --method ga-dtw` meets them
            subprocess.run([*EXE, "simulate", "A", "--out", str(Path(tmp) / "A"), "--seed", "0", "-q"], cwd=REPO, check=True)
            own = evaluate(load_session(Path(tmp) / "A", raw=True), method="ga-dtw", estimator="wb3")
        for name, label in (("wb3", "the WB-3 EKF's attitudes"), ("ic3", "the InertiaCube3's")):
            al = own.devices[name].alignment
            rows.append((f"GA+DTW trial A as simulated (seed 0), {label}, runtime_s", al.runtime_s, al.runtime_s, "<= 10", "the trial's own device"))

        sess = session(BROAD["02_undisturbed_slow_rotation_B"])
        t = time.perf_counter()
        d = evaluate(sess, method="ga-dtw", estimator="wb3").devices["imu"]
        rows.append(((f"GA+DTW on BROAD 02 (286 Hz, 3 min; fitness at {d.alignment.diagnostics['fitness_rate_hz']:.0f} Hz), "
                      "whole evaluation"), time.perf_counter() - t, d.alignment.runtime_s, "<= 60", d.alignment.status))
        for method, goal in (("fast", "<= 30"), ("both", "<= 90")):  # the README's main job, and with GA+DTW beside
            with tempfile.TemporaryDirectory() as tmp:
                t = time.perf_counter()
                subprocess.run([*EXE, "paper", "--out", str(Path(tmp) / "p"), "--method", method, "-q"], cwd=REPO, check=True)
                el = time.perf_counter() - t
            rows.append((f"imubench paper --method {method} (whole process)", el, el, goal, ""))
    lines = ["# Speed (issue 15's table)", "", (f"`python bench/speed_table.py --repeat {args.repeat}"
                                                f"{' --skip-long' if args.skip_long else ''}` on this 2-core machine (seconds unless "
                                                "stated; best and median; a long row ran once: its median column is the method's own "
                                                "runtime_s):"), "",
             "| work | best | median | goal | note |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {w} | {b:.3f} | {m:.3f} | {g} | {n} |" for w, b, m, g, n in rows]
    text = "\n".join(lines) + "\n"
    if not args.skip_long:
        write_result(RESULTS, text)
    else:
        write_result(RESULTS.parent / "speed_table_short.md", text)
    print(text)


if __name__ == "__main__":
    main()
