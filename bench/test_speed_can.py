"""Speed of the WB-3 CAN path (pytest-benchmark): writing and reading trial A's CAN log (20,000 samples, 81,000 frames).

Run: python -m pytest bench/test_speed_can.py --benchmark-enable -s
The ten-minute end-to-end run (emulator -> virtual bus -> recorder) is bench/wb3_can_throughput.py.
"""

import pytest

from imubench import io
from imubench.estimators import estimate
from imubench.sim import load_trial, simulate


@pytest.fixture(scope="module")
def trial_a():
    imu = simulate(load_trial("A"), 0).wb3
    return imu, estimate(imu, "wb3")


@pytest.mark.parametrize("suffix", [".can.csv", ".blf"])
def test_write_and_read_trial_a_can_log(benchmark, tmp_path, trial_a, suffix):
    imu, att = trial_a
    if suffix == ".blf":  # BLF needs Unix times
        from imubench.core.series import AttitudeSeries, ImuSeries

        imu = ImuSeries(imu.t_s + 1.7e9, imu.gyr_rad_s, imu.acc_m_s2, imu.mag_uT, frame=imu.frame, clock=imu.clock)
        att = AttitudeSeries(imu.t_s, att.q_wxyz, att.parent, att.child)
    runs = iter(range(100))

    def write_read():
        path = tmp_path / f"a{next(runs)}{suffix}"
        io.write(imu, path, attitude=att)
        return io.read(path)

    rec = benchmark.pedantic(write_read, rounds=3, iterations=1)
    assert rec.metadata["wb3_can"]["lost_frames"] == 0 and len(rec.streams["imu"]) == len(imu)
