"""Speed of the foundation's hot paths (pytest-benchmark).

Run: python -m pytest bench/test_speed_core.py --benchmark-enable
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imubench import io
from imubench.core import markers
from imubench.core import rotations as rot
from imubench.core.resample import slerp
from imubench.core.series import AttitudeSeries, MarkerSeries
from imubench.measures.metrics import attitude_errors

BROAD_02 = Path(__file__).resolve().parents[1] / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
LAYOUT = np.array([[0.0, 0.0, 0.0], [0.12, 0.09, 0.0], [0.0, 0.25, 0.0], [0.35, 0.0, 0.0]])
N = 10_000  # trial A: 100 s of Vicon at 100 Hz


@pytest.fixture(scope="module")
def vicon():
    rng = np.random.default_rng(0)
    q = Rotation.random(N, random_state=rng).as_quat(scalar_first=True)
    pts = rot.rotate(q[:, None], LAYOUT[None]) + [0, 0, 1.2] + rng.normal(0, 1e-4, (N, 4, 3))
    return MarkerSeries(np.arange(N) / 100.0, pts, ("V0", "V1", "V2", "V3"))


def test_three_marker_attitude_10k(benchmark, vicon):
    benchmark(markers.three_marker_attitude, vicon)


def test_fit_attitude_10k(benchmark, vicon):
    layout = dict(zip(vicon.names, LAYOUT))
    benchmark(markers.fit_attitude, vicon, layout)


def test_slerp_irregular_to_10k(benchmark):
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.02, 0.09, 2500))
    src = AttitudeSeries(t, Rotation.random(len(t), random_state=rng).as_quat(scalar_first=True), "a", "b")
    benchmark(slerp, src, np.linspace(t[0], t[-1], N))


def test_metrics_10k(benchmark):
    rng = np.random.default_rng(2)
    a, b = (Rotation.random(N, random_state=rng).as_quat(scalar_first=True) for _ in range(2))
    benchmark(attitude_errors, a, b)


def test_read_vicon_csv_10k(benchmark, vicon, tmp_path):
    path = tmp_path / "v.csv"
    io.write(vicon, path)
    benchmark(io.read, path)


def test_read_broad_trial(benchmark):
    benchmark(io.read, BROAD_02)
