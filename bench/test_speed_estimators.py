"""Speed of the WB-3 EKF kernel beside vqf and imufusion, per sample, in one run (pytest-benchmark).

Run: python -m pytest bench/test_speed_estimators.py --benchmark-enable
Each test records ``us_per_sample`` in the benchmark's extra info (shown with
``--benchmark-columns=min,mean,max`` and saved by ``--benchmark-json``). The issue's goal:
the kernel at 1000x real time at 200 Hz, i.e. at most 5 microseconds per sample.
"""

import pytest

from imubench.core.series import ImuSeries
from imubench.estimators import estimate
from imubench.estimators import wb3 as W
from imubench.sim import load_trial, simulate


@pytest.fixture(scope="module")
def imu():
    return simulate(load_trial("A"), 0).wb3  # 100 s at 200 Hz: 20,000 samples


def per_sample(benchmark, fn, imu, rounds=5):
    W.run(ImuSeries(imu.t_s[:10], imu.gyr_rad_s[:10], imu.acc_m_s2[:10], imu.mag_uT[:10], frame="s"))  # compile outside the timing
    benchmark.pedantic(fn, rounds=rounds, iterations=1, warmup_rounds=1)
    if benchmark.stats is not None:
        benchmark.extra_info["us_per_sample"] = benchmark.stats.stats.mean / len(imu) * 1e6
        print(f"\n{benchmark.name}: {benchmark.extra_info['us_per_sample']:.3f} us/sample ({len(imu)} samples)")


def test_wb3_kernel(benchmark, imu):
    per_sample(benchmark, lambda: W.run(imu), imu)


def test_wb3_filterpy_reference(benchmark, imu):
    part = ImuSeries(imu.t_s[:2000], imu.gyr_rad_s[:2000], imu.acc_m_s2[:2000], imu.mag_uT[:2000], frame="s")
    per_sample(benchmark, lambda: W.run_reference(part), part, rounds=2)


@pytest.mark.parametrize("name", ["vqf9d", "imufusion"])
def test_baseline(benchmark, imu, name):
    per_sample(benchmark, lambda: estimate(imu, name), imu)

