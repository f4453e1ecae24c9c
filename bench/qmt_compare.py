"""qmt's synchronisation and alignment of an IMU to optical mocap on the BROAD recordings: issue 15's comparison row.

    python3 -m venv /tmp/qmt && /tmp/qmt/bin/pip install qmt h5py
    /tmp/qmt/bin/python bench/qmt_compare.py

qmt (https://github.com/dlaidig/qmt, the BROAD authors' toolbox) is not an imubench dependency, so this script runs in
a Python of its own and reads the BROAD files with h5py. On each 3-minute recording (286 Hz) it estimates the IMU's
orientation with qmt's VQF (not timed), then times what the issue names: ``qmt.syncOptImu`` (the clock: offset and
rate from the angular rates) and ``qmt.alignOptImuByMinimizingRmse`` (``q_body`` and ``q_world``) on the IMU
attitude resampled onto the optical timestamps by the found clock. imubench's own row is the fast method's
``runtime_s`` and the whole ``imubench score ... --method fast`` process (bench/speed_table.py). Writes
bench/results/qmt_compare.md.
"""

from __future__ import annotations

import time
from importlib.metadata import version
from pathlib import Path

import h5py
import numpy as np
import qmt
from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
NAMES = ("02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B")


def main() -> None:
    rows = []
    for name in NAMES:
        with h5py.File(REPO / "data" / "broad" / f"{name}.hdf5", "r") as f:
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
        rows.append(f"| {name} | {t_sync:.1f} | {t_align:.1f} | {t_sync + t_align:.1f} |")
        print(rows[-1], {k: np.round(v, 4).tolist() for k, v in alignment.items() if isinstance(v, np.ndarray)}, flush=True)
    text = "\n".join([
        "# qmt on the BROAD recordings (issue 15's comparison)", "",
        f"`/tmp/qmt/bin/python bench/qmt_compare.py` (qmt {version('qmt')}; this 2-core machine; seconds).", "",
        "| recording | `syncOptImu` | SLERP onto the optical times + `alignOptImuByMinimizingRmse` | qmt total |",
        "| --- | --- | --- | --- |", *rows, "",
        "imubench's fast method on the same recordings: bench/results/speed_table.md (`runtime_s`, and the whole "
        "`imubench score` process).", ""])
    write_result(Path(__file__).parent / "results" / "qmt_compare.md", text)
    print(text)


if __name__ == "__main__":
    main()
