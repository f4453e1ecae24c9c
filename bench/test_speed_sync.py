"""Speed of synchronisation and alignment (pytest-benchmark), through the evaluation path
(alignment and scoring of one device; the scoring adds about 10 ms).

Run: python -m pytest bench/test_speed_sync.py --benchmark-enable -s
The goals: the fast method at most 0.5 s per device on trial B (issue 15: 0.2 s on a 3-minute recording); GA+DTW (500 x 200) at most
10 s on trial A (10,000 Vicon samples) on this 2-core machine (bench/speed_table.py measures every row of issue 15).
"""

import numpy as np
import pytest
from sync_accuracy import device_stream  # a sibling script in bench/

from imubench.core.markers import to_attitude
from imubench.pipeline.evaluation import Session, evaluate
from imubench.sim import load_trial, simulate


def clean_device(trial):
    sim = simulate(load_trial(trial), 0)
    dev, *_ = device_stream(sim, "ic3", 0.5, np.random.default_rng(7))
    return to_attitude(sim.vicon), dev


def aligned(ref, dev, method):
    return evaluate(Session(ref, {"device": dev}), method=method).devices["device"]


@pytest.fixture(scope="module")
def trial_b():
    return clean_device("B")


def test_fast_method_trial_b(benchmark, trial_b):
    ref, dev = trial_b
    benchmark.pedantic(aligned, args=(ref, dev, "fast"), rounds=5, iterations=1, warmup_rounds=1)


def test_ga_dtw_trial_a(benchmark):
    ref, dev = clean_device("A")
    aligned(ref.subset(ref.t_s < 5), dev, "ga-dtw")  # compile outside the timing
    al = benchmark.pedantic(aligned, args=(ref, dev, "ga-dtw"), rounds=1, iterations=1).alignment
    print(f"\nGA+DTW trial A: {al.runtime_s:.1f} s, {al.diagnostics['evaluations']} evaluations, "
          f"{len(ref)} reference samples, band {al.diagnostics['band_samples']} samples")
