"""Reading a BROAD-sized ROS 2 bag (issue 25: "bags as fast as HDF5").

    python bench/rosbag_read.py [--repeat 3]

Writes BROAD 02 (53,240 IMU and magnetometer samples, 51,534 optical poses) as a ROS 2 bag (sensor_msgs/Imu,
sensor_msgs/MagneticField, geometry_msgs/PoseStamped) into a temporary folder, then times, best of --repeat:
``imubench.io.read`` of the bag, the same with every message deserialised by rosbags (the slow path, as before),
and the whole ``imubench score`` process on the bag and on the HDF5 file (VQF 9D, --method none). Checks that both
paths read the same arrays. Writes bench/results/rosbag_read.md.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from unittest import mock

import numpy as np
from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
BROAD_02 = REPO / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
RESULTS = REPO / "bench" / "results" / "rosbag_read.md"


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    from formats_data import write_bag

    from imubench import io
    from imubench.core.series import AttitudeSeries, ImuSeries
    from imubench.io import rosbag

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    rec = io.read(BROAD_02)
    imu, optical = rec.pick(ImuSeries, "imu"), rec.pick(AttitudeSeries, "optical")
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "broad_bag"
        write_bag(imu, bag, poses=optical, pose_frame=optical.parent)
        fast = io.read(bag)
        with mock.patch.object(rosbag, "_bulk", lambda *a: None):
            slow = io.read(bag)
            t_slow = best(lambda: io.read(bag), args.repeat)
        for name in fast.streams:
            a, b = fast.streams[name], slow.streams[name]
            for field in ("t_s", "q_wxyz", "gyr_rad_s", "acc_m_s2", "mag_uT"):
                if hasattr(a, field):
                    assert np.array_equal(getattr(a, field), getattr(b, field)), (name, field)
        t_fast = best(lambda: io.read(bag), args.repeat)
        score = [sys.executable, "-m", "imubench", "-q", "score", "--filter", "vqf9d", "--method", "none"]
        t_bag = best(lambda: subprocess.run([*score, "--reference", f"{bag}#/optical", "--device", f"imu={bag}#/imu"], check=True), args.repeat)
        t_h5 = best(lambda: subprocess.run([*score, "--reference", f"{BROAD_02}#optical", "--device", f"imu={BROAD_02}#imu"], check=True),
                    args.repeat)
    rows = [("io.read of the bag (bulk)", t_fast, "<= 2"), ("io.read of the bag, every message deserialised (before)", t_slow, "-"),
            ("whole process: score the bag (VQF 9D, --method none)", t_bag, "-"),
            ("whole process: score the HDF5 file (the same)", t_h5, "-")]
    text = "\n".join([
        "# Reading a BROAD-sized ROS 2 bag", "",
        f"`python bench/rosbag_read.py --repeat {args.repeat}` on this 2-core machine (seconds, best of {args.repeat}). BROAD 02 as a "
        f"ROS 2 bag: {len(imu)} sensor_msgs/Imu and MagneticField messages, {len(optical)} geometry_msgs/PoseStamped; both read "
        "paths give the same arrays (checked).", "",
        "| work | seconds | goal |", "| --- | --- | --- |",
        *(f"| {w} | {t:.2f} | {g} |" for w, t, g in rows), ""])
    write_result(RESULTS, text)
    print(text)


if __name__ == "__main__":
    main()
