"""qmt's synchronisation and alignment of an IMU to optical mocap against imubench's fast method, one run, on BROAD.

    pip install -e '.[bench]'      # qmt 0.2.4, the project's optional extra for the benchmarks
    python bench/qmt_compare.py [--repeat 3]

qmt (https://github.com/dlaidig/qmt, the BROAD authors' toolbox) is a peer, not a dependency: the ``bench`` extra
installs it. On each 3-minute recording (286 Hz) it estimates the IMU's orientation with qmt's VQF (not timed), then
times what a user of qmt runs: ``qmt.syncOptImu`` (the clock: offset and rate from the angular rates) and
``qmt.alignOptImuByMinimizingRmse`` (``q_body`` and ``q_world``) on the IMU attitude resampled onto the optical
timestamps by the found clock. In the same process imubench's fast method aligns the same recording's VQF 9D attitude
(``evaluate(..., method="fast")``: its fit's ``runtime_s``), and ``imubench -q score ... --method fast`` is timed as a
whole process (best of ``--repeat``). Both alignments are given as their angle from the dataset's own alignment (BROAD's
optical stream is already in the IMU's frames: q_body and q_world are identity there, so the angle is
convention-free). Writes bench/results/qmt_compare.md.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from importlib.metadata import version
from pathlib import Path

import h5py
import numpy as np
import qmt
from provenance import write_result

from imubench.core import rotations as rot
from imubench.pipeline.evaluation import evaluate
from imubench.pipeline.loading import load_session

REPO = Path(__file__).resolve().parents[1]
NAMES = ("02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B")


def _angle_deg(q) -> float:
    """The angle of rotation of a scalar-first quaternion, degrees."""
    return float(np.degrees(rot.angle_between(np.asarray(q, float), [1.0, 0.0, 0.0, 0.0])))


def _whole_process(path: Path, repeat: int) -> float:
    exe = Path(sys.executable).with_name("imubench")
    argv = [str(exe), "-q", "score", "--reference", f"{path}#optical", "--device", f"imu={path}#imu", "--filter", "vqf9d",
            "--method", "fast"]
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(argv, check=False, capture_output=True)
        best = min(best, time.perf_counter() - start)
    return float(best)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="whole imubench processes per recording (the best is kept)")
    args = parser.parse_args()
    rows, accuracy = [], []
    for name in NAMES:
        path = REPO / "data" / "broad" / f"{name}.hdf5"
        with h5py.File(path, "r") as f:
            rate = float(f.attrs["sampling_rate"])
            gyr, acc, mag, opt = (np.asarray(f[k]) for k in ("imu_gyr", "imu_acc", "imu_mag", "opt_quat"))
        imu_quat = qmt.oriEstVQF(gyr, acc, mag, params={"Ts": 1.0 / rate})
        t0 = time.perf_counter()
        sync = qmt.syncOptImu(opt, rate, gyr, rate, {})
        t_sync = time.perf_counter() - t0
        t0 = time.perf_counter()
        on_opt = qmt.SyncMapper(sync).resample("imu", imu_quat, "opt", len(opt))
        alignment = qmt.alignOptImuByMinimizingRmse(on_opt, opt)
        t_align = time.perf_counter() - t0
        session = load_session(reference=f"{path}#optical", devices=[("imu", f"{path}#imu")], raw=True)
        dev = evaluate(session, method="fast", estimator="vqf9d").devices["imu"]
        fit_s = dev.alignment.runtime_s
        whole = _whole_process(path, args.repeat)
        qmt_total = t_sync + t_align
        rows.append(f"| {name} | {t_sync:.1f} | {t_align:.1f} | {qmt_total:.1f} | {fit_s:.3f} | {whole:.2f} | "
                    f"{qmt_total / fit_s:.0f}x | {qmt_total / whole:.0f}x |")
        q_body_qmt, q_world_qmt = alignment["qImu2Seg"], alignment["qEOpt2EImu"]
        accuracy.append(f"| {name} | {_angle_deg(q_body_qmt):.2f} | {_angle_deg(dev.alignment.q_body):.2f} | "
                        f"{_angle_deg(q_world_qmt):.2f} | {_angle_deg(dev.alignment.q_world):.2f} |")
        print(rows[-1], accuracy[-1], flush=True)
    text = "\n".join([
        "# qmt against imubench's fast method on the BROAD recordings, one run", "",
        f"`python bench/qmt_compare.py --repeat {args.repeat}` (qmt {version('qmt')} from the `bench` extra; this 2-core machine; "
        "seconds). qmt: its clock (`syncOptImu`), then SLERP onto the optical times and `alignOptImuByMinimizingRmse`. "
        "imubench: the fast method's fit (`runtime_s`) on VQF 9D's attitude, and the whole `imubench -q score --reference "
        "F#optical --device imu=F#imu --filter vqf9d --method fast` process (best of the repeats), which also reads the file, "
        "runs the filter and scores.", "",
        "| recording | qmt `syncOptImu` | qmt align | qmt total | imubench fit | imubench whole process | qmt / fit | qmt / whole process |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |", *rows, "",
        "Each alignment's angle from the dataset's own (deg; BROAD's optical stream is in the IMU's frames, so q_body and "
        "q_world are identity there; the raw files, the optical stream's 1/240 s lead not corrected for either):", "",
        "| recording | q_body, qmt | q_body, imubench | q_world, qmt | q_world, imubench |",
        "| --- | --- | --- | --- | --- |", *accuracy, ""])
    write_result(Path(__file__).parent / "results" / "qmt_compare.md", text)
    print(text)


if __name__ == "__main__":
    main()
